"""PySPH's own 2D dam break (pysph.examples.dam_break_2d: WCSPH and all its defaults) made
the L x 2L column of 40 x 80 particles that Talus runs. Two changes, nothing else:

- the example gives its particles the mass and h of its default dx = 0.03 whatever --dx
  says (module globals `m` and `h`); here they follow --dx (m = rho dx^2, h = hdx dx);
- its column is an inclusive lattice, 1/dx + 1 particles across and 2/dx + 1 up, set dx
  off the walls' first layer: here its last column and row are dropped, so that at
  --dx 0.025 the column is 40 x 80 particles filling L x 2L (L = 1 m) from the walls'
  surfaces, dx / 2 off their first layer.

Run by pysph_dam_break.sh; takes the example's options (--dx, --tf, --pfreq, -d, ...).
"""

import numpy as np

import pysph.examples.dam_break_2d as example


class DamBreak40x80(example.DamBreak2D):
    def consume_user_options(self):
        super().consume_user_options()
        example.h = self.h
        example.m = example.ro * self.dx**2

    def create_particles(self):
        fluid, boundary = super().create_particles()
        edge = 0.5 * self.dx
        extra = (fluid.x > example.fluid_column_width + edge) | (
            fluid.y > example.fluid_column_height + edge
        )
        fluid.remove_particles(np.flatnonzero(extra))
        return [fluid, boundary]


if __name__ == "__main__":
    DamBreak40x80().run()
