#!/usr/bin/env python3
"""Prints, for every ab-*.json in the folders named (default: this script's folder; bench/run
--ab writes them), each benchmark's medians of A and B, the median of the rounds' A/B
ratios, the ratio of the best (lowest) times, and every round's ratio.

usage: python3 ratios.py [FOLDER ...]"""
import glob
import json
import os
import statistics as S
import sys

folders = sys.argv[1:] or [os.path.dirname(os.path.abspath(__file__))]
for path in sorted(p for f in folders for p in glob.glob(os.path.join(f, "ab-*.json"))):
    d = json.load(open(path))
    for case, res in d["results"].items():
        for name, v in res.items():
            r = [a / b for a, b in zip(v["A"], v["B"])]
            print(f"{os.path.basename(path):34s} {name:22s} A {S.median(v['A']):.3f} ms  B {S.median(v['B']):.3f} ms  "
                  f"A/B median {S.median(r):.3f}  best/best {min(v['A']) / min(v['B']):.3f}  "
                  f"rounds {' '.join(f'{x:.2f}' for x in r)}")
