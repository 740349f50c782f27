"""pyHarm-os side of ``bench_pyharm.py`` (run with the interpreter that has pyHarm installed).

Builds the Duffing chain of :func:`motorlink.numeric.chain_example` (fixed-free, linear springs 1,
cubic springs kappa between neighbours and to the ground, Rayleigh damping 0.02 K0 + 0.002 M,
forcing F cos(Omega t) on the last mass) from pyHarm elements, runs its nonlinear FRF (harmonic
balance, arc-length continuation, no stability) over the Omega range and prints one JSON line:
``{"N", "points", "seconds", "peak", "peak_omega"}`` (peak: largest first-harmonic amplitude of the
forced DOF over the computed points; a first short run of the same system compiles pyHarm's numba
kernels and is not timed).  Usage: ``python _pyharm_chain.py N H W0 W1 DS_MAX``.
"""
from __future__ import annotations

import json
import logging
import sys
import time

import numpy as np


def chain_input(n: int, H: int, w0: float, w1: float, ds_max: float, kappa=0.05, force=0.05) -> dict:
    K0 = np.diag(np.r_[np.full(n - 1, 2.0), 1.0]) - np.eye(n, k=1) - np.eye(n, k=-1)
    M = np.eye(n)
    C = 0.02 * K0 + 0.002 * M
    connectors = {f"cubic{i}": {"type": "CubicSpring", "connect": {"chain": [i - 1], "INTERNAL": [i]} if i else
                                {"chain": [0]}, "dirs": [0], "k": kappa} for i in range(n)}
    connectors["force"] = {"type": "CosinusForcing", "connect": {"chain": [n - 1]}, "dirs": [0], "amp": force}
    return {
        "system": {"type": "Base", "nh": H, "nti": 8 * H + 4},
        "substructures": {"chain": {"type": "substructure", "ndofs": 1, "matrix": {"M": M, "K": K0, "C": C}}},
        "connectors": connectors,
        "analysis": {"frf": {"study": "frf", "puls_inf": w0, "puls_sup": w1, "ds0": 0.01, "ds_max": ds_max,
                             "ds_min": 1e-8, "verbose": False, "stepsizer": "acceptance"}},
    }


def main(argv: list[str]) -> None:
    from pyHarm.Maestro import Maestro

    n, H = int(argv[0]), int(argv[1])
    w0, w1, ds_max = float(argv[2]), float(argv[3]), float(argv[4])
    logging.disable(logging.CRITICAL)
    Maestro(chain_input(n, H, w0, w0 + 0.01, ds_max)).operate()  # numba compilation, not timed
    idata = chain_input(n, H, w0, w1, ds_max)
    t0 = time.perf_counter()
    m = Maestro(idata)
    m.operate()
    sec = time.perf_counter() - t0
    sols = [s for s in m.nls["frf"].SolList if s.flag_accepted]
    edf = m.system.expl_dofs
    sel = (edf["sub"] == "chain") & (edf["node_num"] == n - 1)
    ic = np.sort(edf[sel & (edf["harm"] == 1) & (edf["cs"] == "c")].index)
    is_ = np.sort(edf[sel & (edf["harm"] == 1) & (edf["cs"] == "s")].index)
    amps = [float(np.hypot(s.x[ic], s.x[is_]).max()) for s in sols]
    oms = [float(s.x[-1]) for s in sols]
    k = int(np.argmax(amps))
    print(json.dumps({"N": n, "points": len(sols), "seconds": sec, "peak": amps[k], "peak_omega": oms[k]}))


if __name__ == "__main__":
    main(sys.argv[1:])
