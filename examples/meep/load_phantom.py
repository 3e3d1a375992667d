#!/usr/bin/env python3
"""Runs a voxphantom phantom in MEEP (Debian's python3-meep).

    voxphantom export head.vdb --to meep --res 2 --freq 900MHz -o head.h5
    python3 examples/meep/load_phantom.py head.h5 --steps 20

The export holds eps_r and sigma (S/m) per voxel as (nx, ny, nz) arrays, voxel (i,j,k) centred at
origin_mm + (i,j,k) * spacing_mm (RAS+). Here MEEP's length unit a is 1 mm, so a frequency f in Hz
is f * a / c in MEEP units, and a conductivity sigma becomes MEEP's D_conductivity
sigma * a / (c * eps0 * eps_r) (MEEP: dD/dt = curl H - sigma_D D), which gives the exported complex
permittivity eps_r + i sigma / (omega eps0) at every frequency. --region i0:i1,j0:j1,k0:k1 cuts a
block of voxels to keep a test cell tiny.
"""
import argparse

import h5py
import meep as mp
import numpy as np

A_M = 1e-3             # MEEP length unit: 1 mm
C0 = 299792458.0
EPS0 = 8.8541878128e-12


class Phantom:
    def __init__(self, path, region=None):
        with h5py.File(path, "r") as f:
            self.eps = f["eps_r"][()]
            self.sigma = f["sigma"][()]
            self.spacing = np.asarray(f.attrs["spacing_mm"], dtype=float)
            self.origin = np.asarray(f.attrs["origin_mm"], dtype=float)
            self.freq_hz = float(f.attrs["frequency_Hz"])
        if region:
            sl = tuple(slice(a, b) for a, b in region)
            self.eps, self.sigma = self.eps[sl], self.sigma[sl]
            self.origin = self.origin + np.array([a for a, _ in region]) * self.spacing
        self.dims = np.array(self.eps.shape)
        self.size_mm = self.dims * self.spacing
        # MEEP's cell is centred on 0; the centre of the block of voxels in RAS mm:
        self.centre_mm = self.origin + (self.dims - 1) / 2 * self.spacing
        self.media = {}

    def voxel(self, p):
        """Voxel (i, j, k) holding the MEEP point p (mm relative to the block's centre)."""
        ijk = np.rint((np.array([p.x, p.y, p.z]) + self.centre_mm - self.origin) / self.spacing).astype(int)
        return tuple(np.clip(ijk, 0, self.dims - 1))

    def medium(self, p):
        v = self.voxel(p)
        key = (self.eps[v], self.sigma[v])
        if key not in self.media:
            e, s = key
            self.media[key] = mp.Medium(epsilon=e, D_conductivity=s * A_M / (C0 * EPS0 * e))
        return self.media[key]

    def simulation(self, resolution=None):
        res = resolution or 1.0 / float(self.spacing.min())  # one pixel per (smallest) voxel edge
        fcen = self.freq_hz * A_M / C0
        src = mp.Source(mp.GaussianSource(fcen, fwidth=fcen), component=mp.Ez, center=mp.Vector3())
        def material(p):  # MEEP tags the function it is given, so a plain function, not a method
            return self.medium(p)

        return mp.Simulation(cell_size=mp.Vector3(*self.size_mm), resolution=res, material_function=material,
                             eps_averaging=False, sources=[src])


def parse_region(s):
    return [tuple(int(x) for x in r.split(":")) for r in s.split(",")] if s else None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("phantom", help="HDF5 file of voxphantom export --to meep")
    ap.add_argument("--steps", type=int, default=20, help="time steps to run")
    ap.add_argument("--region", help="voxel block i0:i1,j0:j1,k0:k1")
    ap.add_argument("--resolution", type=float, help="pixels per mm (default: one per voxel)")
    args = ap.parse_args()
    ph = Phantom(args.phantom, parse_region(args.region))
    sim = ph.simulation(args.resolution)
    sim.init_sim()
    for _ in range(args.steps):
        sim.fields.step()
    ez = sim.get_array(component=mp.Ez, center=mp.Vector3(), size=mp.Vector3(*ph.size_mm))
    print(f"{args.steps} steps at t = {sim.meep_time():.4g} (mm/c); max |Ez| = {np.abs(ez).max():.4g}")


if __name__ == "__main__":
    main()
