//! Reference data and the measures taken alike on a reference and on a run: a table read from
//! a CSV file of `scenes/validation/data/`, and the height, front and misfit of a surface
//! profile h(x).
//!
//! A data file starts with `#` lines that name its source and set-up, then a line of column
//! names, then one row of numbers per line.

use std::path::Path;

/// The columns of a reference data file.
#[derive(Clone, Debug)]
pub struct Table {
    pub names: Vec<String>,
    pub rows: Vec<Vec<f64>>,
    /// The `#` lines at its head, without the `#`: where the data come from.
    pub header: Vec<String>,
}

impl Table {
    /// Reads `path`; an error names the file and line.
    pub fn read(path: &Path) -> Result<Table, String> {
        let text =
            std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        Table::parse(&text).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Parses the text of a data file.
    pub fn parse(text: &str) -> Result<Table, String> {
        let mut header = Vec::new();
        let mut names: Option<Vec<String>> = None;
        let mut rows = Vec::new();
        for (k, line) in text.lines().enumerate() {
            let line = line.trim();
            if let Some(comment) = line.strip_prefix('#') {
                header.push(comment.trim().to_string());
                continue;
            }
            if line.is_empty() {
                continue;
            }
            let Some(names) = &names else {
                names = Some(line.split(',').map(|s| s.trim().to_string()).collect());
                continue;
            };
            let row = line
                .split(',')
                .map(|v| v.trim().parse::<f64>())
                .collect::<Result<Vec<f64>, _>>()
                .map_err(|e| format!("line {}: {e}: {line:?}", k + 1))?;
            if row.len() != names.len() {
                return Err(format!(
                    "line {}: {} values where the header names {} columns",
                    k + 1,
                    row.len(),
                    names.len()
                ));
            }
            rows.push(row);
        }
        let names = names.ok_or("no line of column names")?;
        Ok(Table { names, rows, header })
    }

    /// The values of column `name`.
    pub fn column(&self, name: &str) -> Result<Vec<f64>, String> {
        let k = self
            .names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| format!("no column {name:?} (columns: {})", self.names.join(", ")))?;
        Ok(self.rows.iter().map(|row| row[k]).collect())
    }

    /// The (x, y) pairs of columns `x` and `y` over the rows whose column `key` equals `value`
    /// (to 1e-9), e.g. one time's surface of a file that holds several.
    pub fn pairs_where(&self, key: &str, value: f64, x: &str, y: &str) -> Result<Vec<(f64, f64)>, String> {
        let (keys, xs, ys) = (self.column(key)?, self.column(x)?, self.column(y)?);
        Ok((0..keys.len())
            .filter(|&k| (keys[k] - value).abs() < 1e-9)
            .map(|k| (xs[k], ys[k]))
            .collect())
    }

    /// The (x, y) pairs of columns `x` and `y`.
    pub fn pairs(&self, x: &str, y: &str) -> Result<Vec<(f64, f64)>, String> {
        Ok(self.column(x)?.into_iter().zip(self.column(y)?).collect())
    }
}

/// The widest run of bins without a surface particle that a run's surface bridges
/// ([`Profile::from_surface_bins`]).
pub const MAX_GAP: usize = 2;

/// A surface h(x) on bins of one width: `heights[k]` is the height over the bin centred at
/// `centres[k]` (0 where there is no material).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Profile {
    pub centres: Vec<f64>,
    pub heights: Vec<f64>,
    pub bin: f64,
}

impl Profile {
    /// A profile from (centre, height) points spaced `bin` apart; a non-finite height is 0.
    pub fn new(points: &[(f64, f64)], bin: f64) -> Profile {
        Profile {
            centres: points.iter().map(|p| p.0).collect(),
            heights: points
                .iter()
                .map(|p| if p.1.is_finite() { p.1.max(0.0) } else { 0.0 })
                .collect(),
            bin,
        }
    }

    /// A profile of a run's surface bins, `bin` wide from `left`, as the surface probes hold
    /// them: NaN where no free-surface particle lies in a bin. A gap of at most
    /// `MAX_GAP` bins between two bins with a surface lies inside the material (its top
    /// particles are not tagged free surface there) and takes the line between them; any
    /// other bin holds no material.
    pub fn from_surface_bins(left: f64, bin: f64, heights: &[f64]) -> Profile {
        let mut filled: Vec<f64> = heights.to_vec();
        let known: Vec<usize> = (0..heights.len()).filter(|&k| heights[k].is_finite()).collect();
        for pair in known.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            if b - a > 1 && b - a - 1 <= MAX_GAP {
                for (k, h) in filled.iter_mut().enumerate().take(b).skip(a + 1) {
                    let s = (k - a) as f64 / (b - a) as f64;
                    *h = heights[a] + s * (heights[b] - heights[a]);
                }
            }
        }
        let points: Vec<(f64, f64)> = (filled.iter().enumerate())
            .map(|(k, &h)| (left + (k as f64 + 0.5) * bin, h))
            .collect();
        Profile::new(&points, bin)
    }

    /// A profile of bins `bin` wide from centres spaced evenly: the data files' layout, whose
    /// spacing is the bin width.
    pub fn from_points(points: &[(f64, f64)]) -> Profile {
        let bin = match points {
            [a, b, ..] => b.0 - a.0,
            _ => 0.0,
        };
        Profile::new(points, bin)
    }

    /// The tallest height.
    pub fn height(&self) -> f64 {
        self.heights.iter().copied().fold(0.0, f64::max)
    }

    /// The front where the surface is at least `depth` deep: the outer edge of the outermost
    /// bin that deep, the way the runout probe measures a run's; 0 if none is.
    pub fn front(&self, depth: f64) -> f64 {
        (0..self.heights.len())
            .rev()
            .find(|&k| self.heights[k] >= depth)
            .map_or(0.0, |k| self.centres[k] + 0.5 * self.bin)
    }

    /// h at `x`: linear between bin centres, the first or last height beyond them within half
    /// a bin, 0 further out.
    pub fn at(&self, x: f64) -> f64 {
        let (c, h) = (&self.centres, &self.heights);
        let n = c.len();
        if n == 0 || x < c[0] - 0.5 * self.bin || x > c[n - 1] + 0.5 * self.bin {
            return 0.0;
        }
        let k = c.partition_point(|&ck| ck <= x);
        match k {
            0 => h[0],
            k if k == n => h[n - 1],
            k => {
                let s = (x - c[k - 1]) / (c[k] - c[k - 1]);
                h[k - 1] + s * (h[k] - h[k - 1])
            }
        }
    }

    /// The root-mean-square difference of `self` from `reference` at the reference's bins that
    /// hold material (its extent).
    pub fn rms_from(&self, reference: &Profile) -> f64 {
        let (sum, count) = reference
            .centres
            .iter()
            .zip(&reference.heights)
            .filter(|(_, h)| **h > 0.0)
            .fold((0.0, 0usize), |(sum, count), (&x, &h)| {
                let d = self.at(x) - h;
                (sum + d * d, count + 1)
            });
        if count == 0 {
            f64::NAN
        } else {
            (sum / count as f64).sqrt()
        }
    }

    /// The profile with x scaled by `sx` and h by `sh` (to units of a length, say).
    pub fn scaled(&self, sx: f64, sh: f64) -> Profile {
        Profile {
            centres: self.centres.iter().map(|x| x * sx).collect(),
            heights: self.heights.iter().map(|h| h * sh).collect(),
            bin: self.bin * sx,
        }
    }

    /// (x, h) points, for plots: up to the first bin past the last that holds material.
    pub fn points(&self) -> Vec<(f64, f64)> {
        let end = self.heights.iter().rposition(|&h| h > 0.0).map_or(0, |k| k + 2);
        (self.centres.iter().copied())
            .zip(self.heights.iter().copied())
            .take(end)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_reads_its_header_columns_and_rows_and_names_a_bad_line() {
        let table = Table::parse("# source\n# set-up\nx,h\n0.0,1.0\n0.5,0.25\n").unwrap();
        assert_eq!(table.header, ["source", "set-up"]);
        assert_eq!(table.column("h").unwrap(), [1.0, 0.25]);
        assert!(table.column("y").unwrap_err().contains("columns: x, h"));
        let bad = Table::parse("x,h\n0.0,1.0\n0.5,oops\n").unwrap_err();
        assert!(bad.starts_with("line 3"), "{bad}");
        let short = Table::parse("x,h\n0.0\n").unwrap_err();
        assert!(short.contains("1 values"), "{short}");
    }

    #[test]
    fn a_profile_measures_height_front_and_misfit_the_same_way_for_any_source() {
        // Bins 0.1 wide: 1.0, 0.5, 0.2, 0.05, 0.
        let p = Profile::from_points(&[(0.05, 1.0), (0.15, 0.5), (0.25, 0.2), (0.35, 0.05), (0.45, 0.0)]);
        assert_eq!(p.height(), 1.0);
        assert!((p.front(0.1) - 0.3).abs() < 1e-12);
        assert!((p.front(0.01) - 0.4).abs() < 1e-12);
        assert_eq!(p.front(2.0), 0.0);
        assert!((p.at(0.1) - 0.75).abs() < 1e-12);
        assert_eq!(p.at(0.01), 1.0);
        assert_eq!(p.at(0.6), 0.0);
        assert_eq!(p.rms_from(&p), 0.0);
        // Raised by 0.1 everywhere the reference has material: an RMS of 0.1.
        let raised =
            Profile::from_points(&[(0.05, 1.1), (0.15, 0.6), (0.25, 0.3), (0.35, 0.15), (0.45, 0.1)]);
        assert!((raised.rms_from(&p) - 0.1).abs() < 1e-12);
    }

    #[test]
    fn a_surface_bridges_a_short_gap_of_untagged_bins_but_not_a_wide_one() {
        let nan = f64::NAN;
        let p = Profile::from_surface_bins(0.0, 1.0, &[nan, 4.0, nan, nan, 1.0, nan, nan, nan, 2.0, nan]);
        assert_eq!(p.heights, [0.0, 4.0, 3.0, 2.0, 1.0, 0.0, 0.0, 0.0, 2.0, 0.0]);
        assert_eq!(p.centres[1], 1.5);
    }
}
