#!/usr/bin/env python3
"""Whether two history.csv files are the same in every column but those the clock measures (wall and
RVE times, rank imbalances, the migrations that follow them): a restart's check.
usage: same_history.py A B LABEL"""
import csv
import sys

CLOCK = {"wall_time", "point_seconds_total", "point_seconds_slowest_rank", "rank_imbalance", "rank_work_imbalance",
         "migrated_points"}
a = list(csv.DictReader(open(sys.argv[1])))
b = list(csv.DictReader(open(sys.argv[2])))
assert len(a) == len(b), (len(a), len(b))
for ra, rb in zip(a, b):
    for k in ra:
        if k not in CLOCK:
            assert ra[k] == rb[k], (ra["step"], k, ra[k], rb[k])
print(sys.argv[3], "writes the same history")
