"""Rewrite golden_open_loop.csv. Run by hand only after a deliberate model change:

    python tests/sitl/plant/regenerate_golden.py

CI never runs this; the test compares against the committed file.
"""

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from golden import rollout

from sitl.plant import load_vehicle

HEADER = "t,u,v,w,p,q,r,x,y,z,phi,theta,psi,delta_s,delta_r,n"

if __name__ == "__main__":
    out = Path(__file__).with_name("golden_open_loop.csv")
    np.savetxt(out, rollout(load_vehicle()), delimiter=",", header=HEADER, fmt="%.17g")
    print(f"wrote {out}")
