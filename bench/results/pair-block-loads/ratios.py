#!/usr/bin/env python3
"""Prints, for every ab-*.json here (bench/run --ab), each benchmark's medians of A and B, the
median of the rounds' A/B ratios, the ratio of the best (lowest) times, and every round's ratio."""
import glob
import json
import os
import statistics as S

here = os.path.dirname(os.path.abspath(__file__))
for path in sorted(glob.glob(os.path.join(here, "ab-*.json"))):
    d = json.load(open(path))
    for case, res in d["results"].items():
        for name, v in res.items():
            r = [a / b for a, b in zip(v["A"], v["B"])]
            print(f"{os.path.basename(path):34s} {name:22s} A {S.median(v['A']):.3f} ms  B {S.median(v['B']):.3f} ms  "
                  f"A/B median {S.median(r):.3f}  best/best {min(v['A']) / min(v['B']):.3f}  "
                  f"rounds {' '.join(f'{x:.2f}' for x in r)}")
