#!/usr/bin/python3
"""Puts two `sgalign eval` reports of the same data side by side: the paper-faithful model
(variant sgaligner) and the pose-invariant one (sgalign-inv), in the same-frame and the moved
setting, for every task both reports hold.

  /usr/bin/python3 scripts/compare-results.py PAPER.json INVARIANT.json --out SECTION.md \
      [--earlier EARLIER_PAPER.json EARLIER_INVARIANT.json]

--earlier adds a table of each model's headline figures, an earlier report against the
current one (e.g. before and after a change of the benchmark).

Writes one markdown section (to --out, or stdout). Both reports must come from the same data
set, split and seed (checked). Exit status: 0 done, 1 the reports do not match, 2 bad usage.
"""

import argparse
import json
import sys

SETTINGS = ("same_frame", "moved")
SETTING_NAMES = {"same_frame": "same frame", "moved": "moved"}
MODALITIES = (("P", "P"), ("P+S", "P + S"), ("P+S+R", "P + S + R"), ("all", "all"))
SETS = (("gt", "ground-truth graphs"), ("rel_removed", "(i) relationships removed"),
        ("obj_removed", "(ii) objects removed"),
        ("rel_obj_removed", "(iii) relationships and objects removed"),
        ("wrong_labels", "(iv) wrong labels"),
        ("wrong_labels_rels", "(v) wrong labels and relationships"),
        ("predicted", "predicted graphs"))


def get(d, *path):
    for key in path:
        if not isinstance(d, dict) or key not in d:
            return None
        d = d[key]
    return d


def fmt(value, digits=3, scale=1.0):
    if value is None:
        return "-"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int) or (isinstance(value, float) and value.is_integer() and value > 1):
        return str(int(value * scale))
    if isinstance(value, float):
        return f"{value * scale:.{digits}f}"
    return str(value)


def row(cells):
    return "| " + " | ".join(cells) + " |"


def header(cells):
    return [row(cells), row(["---"] * len(cells))]


def node_matching(paper, inv, out):
    if "node_matching" not in paper or "node_matching" not in inv:
        return
    out.append("### Node matching (ground-truth graphs, candidates = all other nodes)")
    out.append("")
    cells = ["Modalities"]
    for s in SETTINGS:
        cells += [f"paper {SETTING_NAMES[s]} MRR / H@1", f"invariant {SETTING_NAMES[s]} MRR / H@1"]
    out += header(cells)
    for key, name in MODALITIES:
        cells = [name]
        for s in SETTINGS:
            for report in (paper, inv):
                m = get(report, "node_matching", s, "gt", key)
                cells.append(f"{fmt(get(m, 'mrr'))} / {fmt(get(m, 'hits@1'))}" if m else "-")
        out.append(row(cells))
    out.append("")
    out.append("Scene-graph alignment recall and in-graph alignment rate (all modalities):")
    out.append("")
    cells = ["Setting", "Model", "SGAR R@top-2", "SGAR R@top-50%", "SGAR R@all", "IGAR"]
    out += header(cells)
    for s in SETTINGS:
        for label, report in (("paper", paper), ("invariant", inv)):
            m = get(report, "node_matching", s, "gt", "all")
            if m:
                out.append(row([SETTING_NAMES[s], label, fmt(m.get("sgar_top2")),
                                fmt(m.get("sgar_top50")), fmt(m.get("sgar_all")),
                                fmt(m.get("igar"))]))
    out.append("")
    out.append("Noise scenarios and predicted graphs (all modalities, MRR / Hits@1):")
    out.append("")
    cells = ["Graphs"] + [f"{m} {SETTING_NAMES[s]}" for s in SETTINGS
                          for m in ("paper", "invariant")]
    out += header(cells)
    for key, name in SETS:
        cells = [name]
        for s in SETTINGS:
            for report in (paper, inv):
                m = get(report, "node_matching", s, key, "all")
                cells.append(f"{fmt(get(m, 'mrr'))} / {fmt(get(m, 'hits@1'))}" if m else "-")
        out.append(row(cells))
    out.append("")
    extra = [(k, n) for k, n in (("verified", "after geometric verification"),
                                 ("assignment", "one-to-one assignment"),
                                 ("refined", "after the shared-frame refinement"),
                                 ("refined_assignment",
                                  "one-to-one assignment after the shared-frame refinement"))
             if get(inv, "node_matching", "moved", "gt", "all", k) is not None]
    for key, name in extra:
        out.append(f"Node matching {name} (all modalities, ground-truth graphs):")
        out.append("")
        metrics = sorted(k for k, v in get(inv, "node_matching", "moved", "gt", "all", key).items()
                         if isinstance(v, (int, float)))
        out += header(["Setting", "Model"] + metrics)
        for s in SETTINGS:
            for label, report in (("paper", paper), ("invariant", inv)):
                m = get(report, "node_matching", s, "gt", "all", key)
                if m:
                    out.append(row([SETTING_NAMES[s], label] + [fmt(m.get(x)) for x in metrics]))
        out.append("")
    if get(inv, "node_matching", "moved", "gt", "all", "refined") is None:
        return

    def ranking_cell(report, s, key, rank, assign):
        v = get(report, "node_matching", s, key, "all", rank)
        a = get(report, "node_matching", s, key, "all", assign)
        return (f"{fmt(get(v, 'mrr'))} / {fmt(get(v, 'hits@1'))}, F1 {fmt(get(a, 'f1'))}"
                if v and a else "-")

    def sgar_cell(report, s, key, rank, _assign):
        v = get(report, "node_matching", s, key, "all", rank)
        if not v or get(v, "sgar_all") is None:
            return "-"
        return " / ".join(fmt(get(v, k)) for k in ("sgar_top2", "sgar_top50", "sgar_all"))

    every_set_table(paper, inv, out,
                    "Every graph set, all modalities: verified MRR / Hits@1 and assignment F1 of "
                    "the paper-faithful model, of the invariant one, and of the invariant one "
                    "refined in the shared frame (the service's default):", ranking_cell)
    every_set_table(paper, inv, out,
                    "Every graph set, all modalities: SGAR R@top-2 / R@top-50% / R@all of the "
                    "same verified and refined rankings (each anchor's top-1 among the "
                    "reference's nodes):", sgar_cell)


def every_set_table(paper, inv, out, caption, cell):
    """One row per graph set; per setting the paper-faithful and invariant verified rankings and
    the refined one, each cell(report, setting, set, ranking key, assignment key)."""
    out.append(caption)
    out.append("")
    cells = ["Graphs"]
    for s in SETTINGS:
        cells += [f"{m} {SETTING_NAMES[s]}" for m in ("paper", "invariant", "refined")]
    out += header(cells)
    for key, name in SETS:
        cells = [name]
        for s in SETTINGS:
            for report, rank, assign in ((paper, "verified", "assignment"),
                                         (inv, "verified", "assignment"),
                                         (inv, "refined", "refined_assignment")):
                cells.append(cell(report, s, key, rank, assign))
        out.append(row(cells))
    out.append("")


def overlap_check(paper, inv, out):
    if "overlap_check" not in paper or "overlap_check" not in inv:
        return
    out.append("### Overlap check (precision / recall / F1, %)")
    out.append("")
    out += header(["Setting", "Method", "thresholds", "average precision", "best F1",
                   "ms per pair"])
    for s in SETTINGS:
        rows = [("paper xi", get(paper, "overlap_check", s, "sgaligner")),
                ("invariant xi", get(inv, "overlap_check", s, "sgaligner"))]
        for label, report in (("paper", paper), ("invariant", inv)):
            for method in sorted(get(report, "overlap_check", s) or {}):
                if method not in ("sgaligner", "full_cloud", "pairs", "speedup") and isinstance(
                        get(report, "overlap_check", s, method), dict):
                    rows.append((f"{label} {method}", get(report, "overlap_check", s, method)))
        rows.append(("full-cloud baseline", get(paper, "overlap_check", s, "full_cloud")))
        for name, m in rows:
            if not m:
                continue
            thresholds = "; ".join(
                f"> {t}: {fmt(get(d, 'precision'), 1, 100)} / {fmt(get(d, 'recall'), 1, 100)} / "
                f"{fmt(get(d, 'f1'), 1, 100)}" for t, d in sorted(get(m, "thresholds").items()))
            ms = get(m, "ms_per_pair", "total")
            out.append(row([SETTING_NAMES[s], name, thresholds, fmt(get(m, "average_precision")),
                            fmt(get(m, "best_f1", "f1"), 1, 100), fmt(ms, 1)]))
    out.append("")


def registration(paper, inv, out):
    if "registration" not in paper or "registration" not in inv:
        return
    out.append("### Registration (all evaluated pairs)")
    out.append("")
    out += header(["Setting", "Method", "RR (%)", "RRE (deg)", "RTE (cm)", "FMR (%)", "CD",
                   "ms per pair"])
    for s in SETTINGS:
        rows = []
        for k, name in (("k1", "K = 1"), ("k2", "K = 2"), ("k3", "K = 3")):
            rows.append((f"paper {name}", get(paper, "registration", s, k)))
            rows.append((f"invariant {name}", get(inv, "registration", s, k)))
        rows.append(("paper verified", get(paper, "registration", s, "verified")))
        rows.append(("invariant verified", get(inv, "registration", s, "verified")))
        rows.append(("ground-truth node matches", get(paper, "registration", s, "anchors")))
        rows.append(("full-cloud baseline", get(paper, "registration", s, "full_cloud")))
        for name, m in rows:
            if not m:
                continue
            out.append(row([SETTING_NAMES[s], name, fmt(get(m, "rr"), 1, 100), fmt(get(m, "rre")),
                            fmt(get(m, "rte"), 2), fmt(get(m, "fmr"), 1, 100),
                            fmt(get(m, "cd"), 5), fmt(get(m, "ms_per_pair"), 0)]))
    out.append("")


def mosaicking(paper, inv, out):
    if "mosaicking" not in paper or "mosaicking" not in inv:
        return
    out.append("### Mosaicking (Acc / Comp in m; precision / recall / F1 in %)")
    out.append("")
    out += header(["Setting", "Method", "Acc", "Comp", "Precision", "Recall", "F1"])
    for s in SETTINGS:
        for name, m in (("paper", get(paper, "mosaicking", s, "sgaligner")),
                        ("invariant", get(inv, "mosaicking", s, "sgaligner")),
                        ("full-cloud baseline", get(paper, "mosaicking", s, "full_cloud")),
                        ("ground-truth poses", get(paper, "mosaicking", s, "ground_truth"))):
            if m:
                out.append(row([SETTING_NAMES[s], name, fmt(get(m, "acc"), 4),
                                fmt(get(m, "comp"), 4), fmt(get(m, "precision"), 1, 100),
                                fmt(get(m, "recall"), 1, 100), fmt(get(m, "f1"), 1, 100)]))
    out.append("")


def with_ci(section, key):
    """A figure and its 95 % interval by room (key + "_ci") where the report has one."""
    value = get(section, key)
    ci = get(section, key + "_ci")
    text = fmt(value)
    if value is not None and isinstance(ci, list) and len(ci) == 2:
        text += f" [{ci[0]:.3f}, {ci[1]:.3f}]"
    return text


def assignment_f1(r, s):
    cell = get(r, "node_matching", s, "gt", "all")
    refined = get(cell, "refined_assignment", "f1")
    return fmt(refined if refined is not None else get(cell, "assignment", "f1"))


HEADLINES = (
    ("MRR (GT, all modalities)", lambda r, s: with_ci(get(r, "node_matching", s, "gt", "all"), "mrr")),
    ("Hits@1", lambda r, s: with_ci(get(r, "node_matching", s, "gt", "all"), "hits@1")),
    ("verified MRR", lambda r, s: with_ci(get(r, "node_matching", s, "gt", "all", "verified"), "mrr")),
    ("refined MRR", lambda r, s: with_ci(get(r, "node_matching", s, "gt", "all", "refined"), "mrr")),
    ("assignment F1 (refined where refined)", assignment_f1),
    ("overlap check F1, verified decision", lambda r, s: fmt(
        get(r, "overlap_check", s, "verified", "decision", "f1"))),
    ("registration RR, verified", lambda r, s: with_ci(get(r, "registration", s, "verified"), "rr")),
    ("registration RR, full-cloud baseline", lambda r, s: fmt(get(r, "registration", s, "full_cloud", "rr"))),
    ("registration ms per pair, verified", lambda r, s: fmt(
        get(r, "registration", s, "verified", "ms_per_pair"), 0)),
    ("mosaicking F1", lambda r, s: fmt(get(r, "mosaicking", s, "sgaligner", "f1"))),
)


def earlier_vs_now(models, out):
    """models: (name, earlier report, current report); one row per headline figure and setting."""
    out += ["## Earlier benchmark against the realistic one", "",
            "Each model's headline figures on the test split of the benchmark before the realistic "
            "generator (its report as shipped then) and now (retrained, thresholds chosen on "
            "validation); brackets: 95 % intervals by room, which the earlier reports did not have.",
            ""] + header(["model", "figure", "setting", "earlier", "realistic"])
    for name, earlier, now in models:
        for title, read in HEADLINES:
            for s in SETTINGS:
                out.append(row([name, title, SETTING_NAMES[s], read(earlier, s), read(now, s)]))
    out.append("")


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("paper")
    p.add_argument("invariant")
    p.add_argument("--earlier", nargs=2, metavar=("PAPER", "INVARIANT"),
                   help="the two models' earlier reports: adds the earlier-vs-now table")
    p.add_argument("--out")
    args = p.parse_args(argv)
    try:
        with open(args.paper, encoding="utf-8") as f:
            paper = json.load(f)
        with open(args.invariant, encoding="utf-8") as f:
            inv = json.load(f)
    except (OSError, json.JSONDecodeError) as e:
        print(f"compare-results: {e}", file=sys.stderr)
        return 2
    for key in ("dataset", "split", "seed", "preset"):
        if get(paper, "meta", key) != get(inv, "meta", key):
            print(f"compare-results: the reports differ in meta.{key}: "
                  f"{get(paper, 'meta', key)!r} vs {get(inv, 'meta', key)!r}", file=sys.stderr)
            return 1
    out = ["## Paper-faithful vs pose-invariant, side by side", "",
           f"Same data ({get(paper, 'meta', 'dataset')}, split {get(paper, 'meta', 'split')}, "
           f"seed {get(paper, 'meta', 'seed')}); paper: `{get(paper, 'meta', 'command')}`; "
           f"invariant: `{get(inv, 'meta', 'command')}`. Made by "
           f"`/usr/bin/python3 scripts/compare-results.py {args.paper} {args.invariant}`.", ""]
    node_matching(paper, inv, out)
    overlap_check(paper, inv, out)
    registration(paper, inv, out)
    mosaicking(paper, inv, out)
    if args.earlier:
        try:
            with open(args.earlier[0], encoding="utf-8") as f:
                earlier_paper = json.load(f)
            with open(args.earlier[1], encoding="utf-8") as f:
                earlier_inv = json.load(f)
        except (OSError, json.JSONDecodeError) as e:
            print(f"compare-results: {e}", file=sys.stderr)
            return 2
        earlier_vs_now([("sgaligner", earlier_paper, paper), ("sgalign-inv", earlier_inv, inv)], out)
    text = "\n".join(out) + "\n"
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
