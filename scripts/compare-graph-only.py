#!/usr/bin/python3
"""Graph-only matching next to the full model: two `sgalign eval` reports of the same data and
split, one of the pose-invariant model (points and graph) and one of the graph-only model
(sgalign-graph: structure, relationships and attributes on object positions), side by side.

  /usr/bin/python3 scripts/compare-graph-only.py FULL.json GRAPH.json [--out SECTION.md]

Per setting and graph set: the first pass's MRR and Hits@1 (95 % intervals by room), the
pipeline's ranking (the service's Align: for the full model with its pose search) and the
assignment F1; then registration (the pipeline's Register: ICP from the pose for the full model,
the verified fit of the object centres for the graph-only one) and the verified overlap decision.
Exit status: 0 done, 1 the reports do not match, 2 bad usage.
"""

import argparse
import json
import sys

SETTINGS = (("same_frame", "same frame"), ("moved", "moved"))
SETS = (("gt", "ground truth"), ("rel_removed", "(i)"), ("obj_removed", "(ii)"),
        ("rel_obj_removed", "(iii)"), ("wrong_labels", "(iv)"), ("wrong_labels_rels", "(v)"),
        ("predicted", "predicted"))


def get(d, *path):
    for key in path:
        if not isinstance(d, dict) or key not in d:
            return None
        d = d[key]
    return d


def num(v, digits=4):
    return "-" if v is None else f"{v:.{digits}f}"


def with_ci(d, key, digits=4):
    v, ci = get(d, key), get(d, key + "_ci")
    if v is None:
        return "-"
    return num(v, digits) + (f" [{ci[0]:.{digits}f}, {ci[1]:.{digits}f}]" if ci else "")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("full")
    p.add_argument("graph")
    p.add_argument("--out")
    a = p.parse_args()
    full, graph = (json.load(open(f)) for f in (a.full, a.graph))
    for key in ("dataset", "split"):
        if get(full, "meta", key) != get(graph, "meta", key):
            print(f"compare-graph-only: the reports differ in {key}", file=sys.stderr)
            return 1
    meta = graph["meta"]
    out = [f"Split {meta.get('split')}, {get(full, 'meta', 'model_variant')} against "
           f"{meta.get('model_variant')}; first pass = similarity ranking, pipeline = "
           "`AlignmentPipeline::Align` as the service runs it.", ""]
    out.append("| setting | graphs | MRR full | MRR graph-only | Hits@1 full | Hits@1 graph-only "
               "| pipeline MRR full | pipeline MRR graph-only | assignment F1 full | graph-only |")
    out.append("|---|---|---|---|---|---|---|---|---|---|")
    for setting, setting_name in SETTINGS:
        for gset, set_name in SETS:
            f = get(full, "node_matching", setting, gset, "all")
            g = get(graph, "node_matching", setting, gset, "all")
            if f is None or g is None:
                continue
            out.append(
                f"| {setting_name} | {set_name} | {with_ci(f, 'mrr')} | {with_ci(g, 'mrr')} | "
                f"{num(get(f, 'hits@1'))} | {num(get(g, 'hits@1'))} | "
                f"{num(get(f, 'refined', 'mrr'))} | {num(get(g, 'refined', 'mrr'))} | "
                f"{num(get(f, 'refined_assignment', 'f1'))} | "
                f"{num(get(g, 'refined_assignment', 'f1'))} |")
    out += ["", "| setting | RR full | RR graph-only | RRE / RTE of the registered, full | "
            "graph-only | verified overlap F1 full | graph-only |", "|---|---|---|---|---|---|---|"]
    for setting, setting_name in SETTINGS:
        rf = get(full, "registration", setting, "verified")
        rg = get(graph, "registration", setting, "verified")
        of = get(full, "overlap_check", setting, "verified", "decision", "f1")
        og = get(graph, "overlap_check", setting, "verified", "decision", "f1")
        if rf is None or rg is None:
            continue

        def errors(r):
            return f"{num(get(r, 'rre_recalled'), 2)}° / {num(get(r, 'rte_recalled'), 1)} cm"

        out.append(f"| {setting_name} | {with_ci(rf, 'rr', 2)} | {with_ci(rg, 'rr', 2)} | "
                   f"{errors(rf)} | {errors(rg)} | {num(of, 3)} | {num(og, 3)} |")
    text = "\n".join(out) + "\n"
    if a.out:
        open(a.out, "w").write(text)
    else:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
