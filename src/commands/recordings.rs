//! `talus inspect` and `talus export`: what a recording holds, and the recording converted
//! for ParaView, CSV readers and as PNG images.

use super::{Failure, emit};
use crate::{export, recording};
use std::path::{Path, PathBuf};

/// What `talus export` writes.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
    Vtk,
    Csv,
    Png,
}

/// The options of `talus export`.
pub struct ExportOptions {
    /// The .mcap file.
    pub recording: PathBuf,
    pub to: ExportFormat,
    /// The output folder; `None`: vtk/, csv/ or png/ beside the recording.
    pub out: Option<PathBuf>,
    /// CSV: also the point fields of every particle frame.
    pub frames: bool,
    /// PNG: the point field that colours the particles; `None`: speed.
    pub field: Option<String>,
    /// PNG: the times (s) whose nearest frames are rendered; `None`: 6 evenly spaced.
    pub times: Option<Vec<f64>>,
}

pub fn inspect(path: &Path) -> Result<(), Failure> {
    let summary = recording::inspect(path).map_err(|e| Failure::Other(e.to_string()))?;
    emit(&format!("{summary}\n"));
    Ok(())
}

pub fn export(options: ExportOptions) -> Result<(), Failure> {
    let ExportOptions {
        recording,
        to,
        out,
        frames,
        field,
        times,
    } = options;
    if frames && to != ExportFormat::Csv {
        return Err(Failure::Other("--frames is an option of --to csv".into()));
    }
    if (field.is_some() || times.is_some()) && to != ExportFormat::Png {
        return Err(Failure::Other(
            "--field and --times are options of --to png".into(),
        ));
    }
    if let Some(t) = times.iter().flatten().find(|t| !t.is_finite()) {
        return Err(Failure::Other(format!("--times must be finite, got {t}")));
    }
    // A file that is not a recording is refused before any output folder is made.
    recording::inspect(&recording).map_err(|e| Failure::Other(e.to_string()))?;
    let folder = match to {
        ExportFormat::Vtk => "vtk",
        ExportFormat::Csv => "csv",
        ExportFormat::Png => "png",
    };
    let out = out.unwrap_or_else(|| recording.parent().unwrap_or(Path::new(".")).join(folder));
    let report = match to {
        ExportFormat::Vtk => {
            let written = export::vtk(&recording, &out).map_err(Failure::Other)?;
            format!(
                "wrote {} .vtp frames and {} (open it in ParaView)\n",
                written.len() - 1,
                written.last().map_or(String::new(), |p| p.display().to_string())
            )
        }
        ExportFormat::Csv => {
            let written = export::csv(&recording, &out, frames).map_err(Failure::Other)?;
            format!(
                "wrote {} and {} frame files to {}\n",
                written[0].display(),
                written.len() - 1,
                out.display()
            )
        }
        ExportFormat::Png => {
            let field = field.as_deref().unwrap_or("speed");
            let written = export::png(&recording, &out, field, times.as_deref()).map_err(Failure::Other)?;
            written
                .iter()
                .map(|(path, time)| format!("t = {time} s: {}\n", path.display()))
                .collect()
        }
    };
    emit(&report);
    Ok(())
}
