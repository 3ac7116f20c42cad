"""PySPH's own 2D dam break (pysph.examples.dam_break_2d: WCSPH and all its defaults) set to
Marrone et al. (2011)'s geometry, as TrixiParticles.jl validates it and as Talus runs it
(scenes/validation/dam_break_marrone.ron): a water column H = 0.6 m high and W = 2 H wide
against the left wall of a tank 5.366 H long, side walls 3 m high, c0 = 20 sqrt(g H) (the
reference's and Talus's). What is changed, nothing else:

- the example's column (1 x 2 m) and tank (4 x 4 m) are hard-coded in its create_particles:
  here the tank is four layers of the lattice outside its walls' surfaces, as the example
  lays its own (get_2d_tank), and the column is the example's lattice, dx off the first wall
  layers, W / dx x H / dx particles that fill W x H from the walls' surfaces (dx / 2 off
  their first layer). The tank is floor(5.366 H / dx) dx long between the surfaces, as
  TrixiParticles lays it at its own spacing (3.21 m at dx = H / 40; Talus's is 3.2196 m at
  every spacing);
- its c0 = 10 sqrt(2 g 2 m) follows its own column (module global `co`): here 20 sqrt(g H);
- its particles take the mass and h of its default dx = 0.03 whatever --dx says (module
  globals `m` and `h`); here they follow --dx (m = rho dx^2, h = hdx dx), as in
  pysph_dam_break_2d.py, whose application this one extends.

Positions are PySPH's: the left wall's surface is at x = dx / 2, the floor's at y = dx / 2.
Run by pysph_dam_break.sh; takes the example's options (--dx, --tf, --pfreq, -d, ...).
"""

import numpy as np

import pysph.examples.dam_break_2d as example
from pysph.base.utils import get_particle_array
from pysph_dam_break_2d import DamBreak40x80

H = 0.6
W = 2 * H
TANK_HEIGHT = 3.0
LAYERS = 4

example.co = 20 * np.sqrt(example.g * H)


def tank_spacings(dx):
    """The tank's length between the walls' surfaces, in spacings: floor(5.366 H / dx)."""
    return int(np.floor(5.366 * H / dx + 1e-9))


class DamBreakMarrone(DamBreak40x80):
    def create_particles(self):
        dx = self.dx
        # Lattice indices, so that every layer lies on whole spacings: the inner layers at
        # i = 0 and i = n + 1 and the floor's at j = 0, the surfaces half a spacing inside.
        n = tank_spacings(dx)
        i, j = np.mgrid[1 - LAYERS : n + 1 + LAYERS, 1 - LAYERS : round(TANK_HEIGHT / dx) + 1]
        wall = (i <= 0) | (i >= n + 1) | (j <= 0)
        xt, yt = dx * i[wall], dx * j[wall]
        i, j = np.mgrid[1 : round(W / dx) + 1, 1 : round(H / dx) + 1]
        xf, yf = dx * i.ravel(), dx * j.ravel()
        fluid = get_particle_array(name="fluid", x=xf, y=yf, h=example.h, m=example.m, rho=example.ro)
        boundary = get_particle_array(name="boundary", x=xt, y=yt, h=example.h, m=example.m, rho=example.ro)
        self.scheme.setup_properties([fluid, boundary])
        return [fluid, boundary]


if __name__ == "__main__":
    DamBreakMarrone().run()
