"""Regenerate resources/demo.obj (the viewer's built-in demo) from houghcore.synthetic.demo_figure().

Usage: python resources/make_demo.py [OUT.obj]
"""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.demo import DEMO, make_demo

if __name__ == "__main__":
    out = make_demo(sys.argv[1] if len(sys.argv) > 1 else DEMO)
    print(f"wrote {out}")
