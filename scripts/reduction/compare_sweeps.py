#!/usr/bin/env python3
"""Compare two `gear sweep --json` documents of the same sweep (issue 16): a reduced
model's against the full model's.

For every direction and step where the full model's motion is periodic (`period-N`), the relative
difference of every mesh's RMS DTE; and the group jumps (`jumps`: direction and step
index) of both, matched to within one step.

usage: compare_sweeps.py FULL.json REDUCED.json [TOLERANCE]   (tolerance default 0.005)
"""
import json
import sys


def load(path):
    with open(path) as f:
        return json.load(f)


def main():
    full, red = load(sys.argv[1]), load(sys.argv[2])
    tol = float(sys.argv[3]) if len(sys.argv) > 3 else 0.005
    worst, rel_all, periodic, steps, class_changed = 0.0, [], 0, 0, 0
    where = None
    for rf, rr in zip(full["runs"], red["runs"]):
        for sf, sr in zip(rf["steps"], rr["steps"]):
            steps += 1
            if sf["motion"] != sr["motion"]:
                class_changed += 1
            if not sf["motion"].startswith("period"):
                continue
            periodic += 1
            for mf, mr in zip(sf["meshes"], sr["meshes"]):
                a, b = mf["rms_dte_m"], mr["rms_dte_m"]
                e = abs(b - a) / abs(a)
                rel_all.append(e)
                if e > worst:
                    worst, where = e, (rf["direction"], sf["index"], sf["value"], mf["name"])
    jf = sorted((j["direction"], j["index"]) for j in (full.get("jumps") or []))
    jr = sorted((j["direction"], j["index"]) for j in (red.get("jumps") or []))
    unmatched = [j for j in jf if not any(d == j[0] and abs(i - j[1]) <= 1 for d, i in jr)]
    extra = [j for j in jr if not any(d == j[0] and abs(i - j[1]) <= 1 for d, i in jf)]
    rms = (sum(e * e for e in rel_all) / len(rel_all)) ** 0.5 if rel_all else 0.0
    print(f"steps {steps}, periodic in the full model {periodic}, motion class differs at {class_changed}")
    print(f"RMS DTE at periodic steps: largest relative difference {worst:.3e} at {where}, RMS over meshes and steps {rms:.3e}")
    print(f"group jumps: full {len(jf)}, reduced {len(jr)}; full's without a reduced one within one step: {unmatched}; reduced's without a full one: {extra}")
    ok = worst <= tol and not unmatched and not extra
    print("within tolerance" if ok else "NOT within tolerance")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
