#!/usr/bin/python3
"""Two `sgalign eval` reports of one model on one split, side by side: the pipeline's answer
(node matching's 'refined' entries: MRR, Hits@1 with their 95 % intervals by room, the
assignment's F1) for every graph set and frame setting, and the pipeline's registration
('verified': RR with its interval, ms per pair) and overlap decision. For comparing two versions
of the pipeline (e.g. before and after a change of method) on validation.

Where both reports carry per-room sums (`by_room`, in reports made since they were added), a
second table gives the paired difference AFTER - BEFORE of MRR, Hits@1 and assignment F1 with
its 95 % interval: a percentile bootstrap that draws the same rooms for both (2,000 resamples,
seeded), as `sgalign tune` judges a change. A difference whose interval holds 0 is within the
noise of the rooms.

  /usr/bin/python3 scripts/compare-pipelines.py BEFORE.json AFTER.json [--names A B] [--out F.md]

Both reports must name the same data set, split and model (checked). Exit status: 0 done,
1 the reports do not match, 2 bad usage.
"""

import argparse
import json
import random
import sys


def interval(ci):
    return f"[{ci[0]:.4f}, {ci[1]:.4f}]" if ci else ""


def by_room(report, setting, graph_set):
    """{figure: {room: (sum, weight)}} of the pipeline's ranking and assignment, or None."""
    cell = report.get("node_matching", {}).get(setting, {}).get(graph_set, {}).get("all", {})
    ranking = cell.get("refined", {}).get("by_room")
    assignment = cell.get("refined_assignment", {}).get("by_room")
    if ranking is None or assignment is None:
        return None
    out = {"mrr": {}, "hits@1": {}, "f1": {}}
    for room, v in ranking.items():
        out["mrr"][room] = tuple(v["rr"])
        out["hits@1"][room] = tuple(v["hits@1"])
    for room, v in assignment.items():
        out["f1"][room] = tuple(v["f1"])
    return out


def paired_difference(before, after, resamples=2000, seed=20261223):
    """after - before of the pooled ratio, and its 95 % percentile interval over resamples of
    the rooms (the same draw for both; a room one side lacks is empty there)."""
    rooms = sorted(set(before) | set(after))
    zero = (0.0, 0.0)

    def ratio(sums, draw):
        v = sum(sums.get(r, zero)[0] for r in draw)
        w = sum(sums.get(r, zero)[1] for r in draw)
        return v / w if w > 0 else 0.0

    point = ratio(after, rooms) - ratio(before, rooms)
    rng = random.Random(seed)
    diffs = []
    for _ in range(resamples):
        draw = [rooms[rng.randrange(len(rooms))] for _ in rooms]
        diffs.append(ratio(after, draw) - ratio(before, draw))
    diffs.sort()
    return point, (diffs[int(0.025 * (resamples - 1))], diffs[int(0.975 * (resamples - 1))])


def node_rows(report):
    rows = {}
    for setting, sets in report.get("node_matching", {}).items():
        for graph_set, cells in sets.items():
            cell = cells.get("all")
            if not cell or "refined" not in cell:
                continue
            r = cell["refined"]
            rows[(setting, graph_set)] = (r["mrr"], r.get("mrr_ci"), r["hits@1"], r.get("hits@1_ci"),
                                          cell["refined_assignment"]["f1"])
    return rows


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("before")
    parser.add_argument("after")
    parser.add_argument("--names", nargs=2, default=["before", "after"])
    parser.add_argument("--out")
    args = parser.parse_args()
    reports = [json.load(open(p)) for p in (args.before, args.after)]
    keys = ("dataset", "split", "model")
    metas = [{k: r["meta"].get(k) for k in keys} for r in reports]
    if metas[0] != metas[1]:
        print(f"compare-pipelines: the reports differ in {metas[0]} vs {metas[1]}", file=sys.stderr)
        return 1
    a, b = args.names
    md = [f"Data `{metas[0]['dataset']}`, split `{metas[0]['split']}`, model "
          f"`{metas[0]['model']}`.\n",
          f"| setting | graphs | MRR {a} | MRR {b} | Hits@1 {a} | Hits@1 {b} | F1 {a} | F1 {b} |",
          "|---|---|---|---|---|---|---|---|"]
    rows = [node_rows(r) for r in reports]
    for key in sorted(rows[0], key=lambda k: (k[0] != "same_frame", k[1] != "gt", k[1])):
        if key not in rows[1]:
            continue
        x, y = rows[0][key], rows[1][key]
        md.append(f"| {key[0]} | {key[1]} | {x[0]:.4f} {interval(x[1])} | {y[0]:.4f} "
                  f"{interval(y[1])} | {x[2]:.4f} {interval(x[3])} | {y[2]:.4f} {interval(y[3])} | "
                  f"{x[4]:.4f} | {y[4]:.4f} |")
    paired = []
    for key in sorted(rows[0], key=lambda k: (k[0] != "same_frame", k[1] != "gt", k[1])):
        sums = [by_room(r, *key) for r in reports]
        if key not in rows[1] or sums[0] is None or sums[1] is None:
            continue
        cells = []
        for figure in ("mrr", "hits@1", "f1"):
            d, ci = paired_difference(sums[0][figure], sums[1][figure])
            cells.append(f"{d:+.4f} [{ci[0]:+.4f}, {ci[1]:+.4f}]")
        paired.append(f"| {key[0]} | {key[1]} | " + " | ".join(cells) + " |")
    if paired:
        md += ["", f"Paired by room, {b} - {a} (95 % interval):", "",
               "| setting | graphs | MRR | Hits@1 | assignment F1 |", "|---|---|---|---|---|"]
        md += paired
    md += ["", f"| setting | RR {a} | RR {b} | ms per pair {a} | ms per pair {b} | "
               f"verified overlap F1 {a} | {b} |", "|---|---|---|---|---|---|---|"]
    for setting in ("same_frame", "moved"):
        regs = [r.get("registration", {}).get(setting, {}).get("verified") for r in reports]
        over = [r.get("overlap_check", {}).get(setting, {}).get("verified", {}).get("decision", {})
                for r in reports]
        if not regs[0] or not regs[1]:
            continue
        md.append(f"| {setting} | {regs[0]['rr']:.3f} {interval(regs[0].get('rr_ci'))} | "
                  f"{regs[1]['rr']:.3f} {interval(regs[1].get('rr_ci'))} | "
                  f"{regs[0]['ms_per_pair']:.0f} | {regs[1]['ms_per_pair']:.0f} | "
                  f"{over[0].get('f1', float('nan')):.3f} | {over[1].get('f1', float('nan')):.3f} |")
    text = "\n".join(md) + "\n"
    if args.out:
        open(args.out, "w").write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
