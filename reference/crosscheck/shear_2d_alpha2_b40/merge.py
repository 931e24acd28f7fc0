#!/usr/bin/python3
"""How this set was made from crosscheck --shear folders: merge.py A B [C ...] DEST, A the LAMMPS set
(P 0/50/100 %), B, C ... YADE sets (each a subset of A's P); checks that every folder holds A's
bimix runs and curves bit for bit (wall time aside), takes the yade rows and curves from the rest."""
import csv, sys, shutil, glob, os
X, YS, dest = sys.argv[1], sys.argv[2:-1], sys.argv[-1]
os.makedirs(dest, exist_ok=True)

def read(path):
    with open(path, newline="") as f:
        r = csv.reader(f)
        head = next(r)
        return head, [row for row in r]

hx, rx = read(f"{X}/crosscheck_shear_runs.csv")
i = {h: k for k, h in enumerate(hx)}
def key(row, drop=("wall_seconds",)):
    return tuple(v for h, v in zip(hx, row) if h not in drop)
bx = {(float(r[i["p_percent"]]), r[i["seed"]], r[i["case"]]): r for r in rx if r[i["code"]] == "bimix"}
hcx, cx = read(f"{X}/crosscheck_shear_curves.csv")
j = {h: k for k, h in enumerate(hcx)}
rows, curves = list(rx), list(cx)
for Y in YS:
    hy, ry = read(f"{Y}/crosscheck_shear_runs.csv")
    assert hx == hy, (hx, hy)
    by = [r for r in ry if r[i["code"]] == "bimix"]
    assert by, f"no bimix rows in {Y}"
    for r in by:
        k = (float(r[i["p_percent"]]), r[i["seed"]], r[i["case"]])
        assert key(bx[k]) == key(r), ("bimix rows differ between sets", bx[k], r)
    rows += [r for r in ry if r[i["code"]] == "yade"]
    hcy, cy = read(f"{Y}/crosscheck_shear_curves.csv")
    assert hcx == hcy
    for P in {float(r[j["p_percent"]]) for r in cy}:
        a = [r for r in cx if r[j["code"]] == "bimix" and float(r[j["p_percent"]]) == P]
        b = [r for r in cy if r[j["code"]] == "bimix" and float(r[j["p_percent"]]) == P]
        assert a == b, f"bimix's P {P} curve differs in {Y}"
    curves += [r for r in cy if r[j["code"]] == "yade"]
order = {"bimix": 0, "lammps": 1, "yade": 2}
rows.sort(key=lambda r: (float(r[i["p_percent"]]), int(r[i["seed"]]), int(r[i["case"]]), order[r[i["code"]]]))
with open(f"{dest}/crosscheck_shear_runs.csv", "w", newline="") as f:
    w = csv.writer(f, lineterminator="\n"); w.writerow(hx); w.writerows(rows)
corder = [(float(r[j["p_percent"]]), int(r[j["case"]]), order[r[j["code"]]]) for r in curves]
curves = [r for _, r in sorted(zip(corder, curves), key=lambda t: t[0])]  # stable: keeps displacement order
with open(f"{dest}/crosscheck_shear_curves.csv", "w", newline="") as f:
    w = csv.writer(f, lineterminator="\n"); w.writerow(hcx); w.writerows(curves)

os.makedirs(f"{dest}/runs", exist_ok=True)
n = 0
for src, code in [(X, "lammps")] + [(Y, "yade") for Y in YS]:
    for p in glob.glob(f"{src}/cases/*/{code}/shear_case*/result/run.json"):
        parts = p.split("/")
        case, sc = parts[-5], parts[-3]
        shutil.copy(p, f"{dest}/runs/{case}_{code}_{sc}.json"); n += 1
print(f"{len(rows)} runs, {len(curves)} curve points, {n} run.json files -> {dest}")
