"""Shared pieces of the export tests: the test volume with its ground truth, and an independent
NumPy evaluation of the Gabriel 1996 Cole-Cole model from data/gabriel1996.tsv."""
import os
import re
import subprocess
import sys

import numpy as np

EPS0 = 8.8541878128e-12


def norm(name):
    return re.sub(r"[^a-z0-9]", "", name.lower())


def gabriel_table():
    path = os.path.join(os.environ.get("VP_SRC", "."), "data", "gabriel1996.tsv")
    rows, hdr = {}, None
    for line in open(path):
        if line.startswith("#"):
            continue
        f = line.rstrip("\n").split("\t")
        if hdr is None:
            hdr = f
            continue
        p = dict(zip(hdr[1:], f[1:]))
        rows[norm(f[0])] = p
        for a in p.get("aliases", "-").split(","):
            if a and a != "-":
                rows.setdefault(norm(a), p)
    return rows


def cole_cole(p, f):
    """(eps_r, sigma S/m) of one parameter row at f Hz."""
    w = 2 * np.pi * f
    eps = complex(float(p["ef"]))
    for n in range(1, 5):
        d, t, a = float(p[f"del{n}"]), float(p[f"tau{n}"]), float(p[f"alf{n}"])
        if d > 0 and t > 0:
            eps += d / (1 + (1j * w * t) ** (1 - a))
    eps += float(p["sig"]) / (1j * w * EPS0)
    return eps.real, -eps.imag * w * EPS0


class Volume:
    """A test label volume: path, labels[k, j, i] (x fastest on disk), geometry, tissues."""

    def __init__(self, path, mode="normal"):
        exe = sys.argv[1]
        r = subprocess.run([exe, path, mode], capture_output=True, text=True)
        if r.returncode != 0:
            print(f"{exe} failed: {r.stderr}")
            sys.exit(1)
        self.path = path
        self.tissues = {}
        for line in open(path + ".truth.tsv"):
            f = line.rstrip("\n").split("\t")
            if f[0] == "dims":
                self.dims = tuple(int(x) for x in f[1:4])
            elif f[0] == "spacing_mm":
                self.spacing = np.array([float(x) for x in f[1:4]])
            elif f[0] == "origin_mm":
                self.origin = np.array([float(x) for x in f[1:4]])
            elif f[0] == "tissue":
                self.tissues[int(f[1])] = {"name": f[2], "gabriel": f[3], "rgb": tuple(int(x) for x in f[4:7])}
        nx, ny, nz = self.dims
        self.labels = np.fromfile(path + ".truth.u16", dtype=np.uint16).reshape(nz, ny, nx)

    def index_of_id(self):
        """Export material index of each tissue id: 0 outside, then tissues in increasing id order."""
        return {0: 0, **{tid: n + 1 for n, tid in enumerate(sorted(self.tissues))}}

    def props(self, freq):
        """eps_r, sigma per tissue id (0: air) at freq Hz, from the independent evaluation."""
        tab = gabriel_table()
        out = {0: (1.0, 0.0)}
        for tid, t in self.tissues.items():
            out[tid] = cole_cole(tab[norm(t["gabriel"])], freq)
        return out

    def maps(self, freq):
        """eps_r and sigma volumes [k, j, i] at freq."""
        pr = self.props(freq)
        eps = np.zeros(self.labels.shape)
        sig = np.zeros(self.labels.shape)
        for tid, (e, s) in pr.items():
            eps[self.labels == tid] = e
            sig[self.labels == tid] = s
        return eps, sig


def openems_dump_errors(path, eps, sig):
    """Worst relative difference between openEMS's material dump (.vtr from --debug-material) and
    the values openEMS's material averaging must give from per-voxel eps, sig ([k, j, i]): on
    every interior edge the mean of the four voxels around it (an x edge from node (i,j,k) touches
    voxels (i, j-1..j, k-1..k)). Returns (dims, x lines in m, {"epsilon": err, "kappa": err}, arrays)."""
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
    r = vtk.vtkXMLRectilinearGridReader()
    r.SetFileName(path)
    r.Update()
    g = r.GetOutput()
    nz, ny, nx = eps.shape
    errs, arrays = {}, {}
    for name, vals in (("epsilon", eps), ("kappa", sig)):
        d = vtk_to_numpy(g.GetPointData().GetArray(name)).reshape(nz + 1, ny + 1, nx + 1, 3)
        arrays[name] = d
        want = [(vals[:-1, :-1, :] + vals[1:, :-1, :] + vals[:-1, 1:, :] + vals[1:, 1:, :]) / 4,
                (vals[:-1, :, :-1] + vals[1:, :, :-1] + vals[:-1, :, 1:] + vals[1:, :, 1:]) / 4,
                (vals[:, :-1, :-1] + vals[:, 1:, :-1] + vals[:, :-1, 1:] + vals[:, 1:, 1:]) / 4]
        got = [d[1:nz, 1:ny, 0:nx, 0], d[1:nz, 0:ny, 1:nx, 1], d[0:nz, 1:ny, 1:nx, 2]]
        errs[name] = max(float(np.max(np.abs(a - b) / np.maximum(b, 1e-3))) for a, b in zip(got, want))
    return g.GetDimensions(), vtk_to_numpy(g.GetXCoordinates()), errs, arrays
