#!/usr/bin/env python3
"""Check a plant set's margins with a compensator at 120 Hz; exit 1 when one is short.
usage: python-margins.py PLANTS.toml COMPENSATOR.toml [GM_DB PM_DEG]"""
import sys
import loopsmith
plants, comp = loopsmith.read_plant_set(sys.argv[1]), loopsmith.read_compensator(sys.argv[2])
gm, pm = (float(sys.argv[3]), float(sys.argv[4])) if len(sys.argv) > 4 else (20.0, 60.0)
m = loopsmith.margins_batch(plants, comp, 120.0)
short = [p.name for i, p in enumerate(plants) if not (m["closed_loop_stable"][i] and m["gain_margin_db"][i] >= gm and m["phase_margin_deg"][i] >= pm)]
print("short:", ", ".join(short) if short else "none")
sys.exit(1 if short else 0)
