#!/usr/bin/python3
"""Writes the synthetic recordings of examples/synthetic (run from this folder).

A static plant y = 2 u1 - 0.5 u2 + 1 with sensor noise (sigma 0.05), sampled every second.
u1 is a staircase (a new level every 200 s), u2 a slow sine plus noise. train.csv is fault-free;
test.csv carries a sensor bias of +0.3 on y_m from t = 1500 s to 1800 s and its ground-truth
flag fault_bias. Deterministic: the same seeds give the same bytes.
"""
import math
import random


def write(path, seed, samples, bias_from=None, bias_to=None):
    rng = random.Random(seed)
    level = rng.uniform(0.0, 1.0)
    with open(path, "w") as out:
        out.write("t,u1,u2,y_m,fault_bias\n")
        for k in range(samples):
            if k % 200 == 0:
                level = rng.uniform(0.0, 1.0)
            u1 = level
            u2 = math.sin(2 * math.pi * k / 700.0) + rng.gauss(0.0, 0.02)
            y = 2.0 * u1 - 0.5 * u2 + 1.0
            fault = bias_from is not None and bias_from <= k < bias_to
            y_m = y + rng.gauss(0.0, 0.05) + (0.3 if fault else 0.0)
            out.write(f"{k},{u1:.6f},{u2:.6f},{y_m:.6f},{1 if fault else 0}\n")


write("train.csv", 1, 3000)
write("test.csv", 2, 3000, 1500, 1800)
