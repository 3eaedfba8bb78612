#!/usr/bin/python3
"""Writes dashboards/sgalign.json, the Grafana dashboard of the sgalign service.

Every metric that service/metrics/service_metrics.cpp defines appears in a panel;
deploy/check-manifests.sh checks that, and that the committed JSON is what this script
writes (run it after changing a panel: /usr/bin/python3 deploy/grafana/make_dashboard.py).
"""
import json
import pathlib

DS = {"type": "prometheus", "uid": "${datasource}"}
RATE = "$__rate_interval"


def target(expr, legend, ref):
    return {"datasource": DS, "expr": expr, "legendFormat": legend, "refId": ref}


def timeseries(title, unit, exprs, description, stack=False):
    refs = "ABCDEFGH"
    return {
        "type": "timeseries",
        "title": title,
        "description": description,
        "datasource": DS,
        "fieldConfig": {
            "defaults": {
                "unit": unit,
                "custom": {"stacking": {"mode": "normal" if stack else "none"},
                           "fillOpacity": 10},
            },
            "overrides": [],
        },
        "options": {"legend": {"displayMode": "list", "placement": "bottom"},
                    "tooltip": {"mode": "multi"}},
        "targets": [target(e, l, refs[i]) for i, (e, l) in enumerate(exprs)],
    }


def stat(title, unit, expr, description):
    return {
        "type": "stat",
        "title": title,
        "description": description,
        "datasource": DS,
        "fieldConfig": {"defaults": {"unit": unit}, "overrides": []},
        "options": {"reduceOptions": {"calcs": ["lastNotNull"]}, "colorMode": "value"},
        "targets": [target(expr, "", "A")],
    }


def quantiles(metric, by):
    return [
        (f"histogram_quantile(0.5, sum by (le, {by}) (rate({metric}_bucket[{RATE}])))",
         f"p50 {{{{{by}}}}}"),
        (f"histogram_quantile(0.99, sum by (le, {by}) (rate({metric}_bucket[{RATE}])))",
         f"p99 {{{{{by}}}}}"),
    ]


ROWS = [
    ("Overview", [
        stat("Queue depth", "short", "max(sgalign_queue_depth)",
             "Tasks not yet acknowledged (ready, delayed and running), from the shared queue."),
        stat("Tasks running", "short", "max(sgalign_queue_in_flight)",
             "Tasks delivered to a worker and not yet acknowledged."),
        stat("Dead letters", "short", "max(sgalign_queue_dead_letters)",
             "Tasks that reached the delivery limit (their jobs failed with ABORTED)."),
        stat("Worker slots", "short", 'sum(sgalign_workers)',
             "Tasks that all processes can run in parallel."),
        stat("Processes up", "short", 'sum(up{job=~"sgalign-.*"})',
             "Front ends and workers answering scrapes."),
        stat("Scenes stored", "short", "max(sgalign_scene_store_scenes)",
             "Scenes in the shared scene store."),
    ]),
    ("Jobs", [
        timeseries("Jobs submitted", "reqps",
                   [(f"sum by (kind) (rate(sgalign_jobs_submitted_total[{RATE}]))", "{{kind}}")],
                   "Jobs accepted by the front ends, per second, by kind.", stack=True),
        timeseries("Jobs completed", "reqps",
                   [(f"sum by (kind, outcome) (rate(sgalign_jobs_completed_total[{RATE}]))",
                     "{{kind}} {{outcome}}")],
                   "Jobs that ended, per second, by kind and outcome.", stack=True),
        timeseries("Job failure ratio", "percentunit",
                   [(f'sum by (kind) (rate(sgalign_jobs_completed_total{{outcome="failed"}}[{RATE}]))'
                     f" / sum by (kind) (rate(sgalign_jobs_completed_total[{RATE}]))", "{{kind}}")],
                   "Share of the ended jobs that failed, by kind."),
        timeseries("Queue", "short",
                   [("max(sgalign_queue_depth)", "depth"),
                    ("max(sgalign_queue_in_flight)", "in flight"),
                    ("max(sgalign_queue_dead_letters)", "dead letters")],
                   "The shared queue: unacknowledged tasks, running tasks, dead letters."),
        timeseries("Queue wait", "s", quantiles("sgalign_job_queue_wait_seconds", "kind"),
                   "Time from enqueue until a worker took the task, by task kind."),
        timeseries("Task run time", "s", quantiles("sgalign_job_run_seconds", "kind"),
                   "Worker run time of a task, by task kind."),
        timeseries("Registrations by estimate", "reqps",
                   [(f"sum by (seed, outcome) (rate(sgalign_registrations_total[{RATE}]))",
                     "{{seed}} {{outcome}}")],
                   "Registrations (register jobs and mosaic pairs) per second by where the "
                   "transform came from; full_cloud is the costly last resort.", stack=True),
        timeseries("Global mosaic pairs", "reqps",
                   [(f"sum by (stage) (rate(sgalign_mosaic_pairs_total[{RATE}]))", "{{stage}}")],
                   "Pairs of global mosaics per second: screened (scored on embeddings), "
                   "candidate (registered), kept and rejected by the pose graph, failed."),
        timeseries("Localisations", "reqps",
                   [(f"sum by (outcome, map) (rate(sgalign_localizations_total[{RATE}]))",
                     "{{outcome}} ({{map}} map)")],
                   "Localize jobs per second by outcome (registered, map_refined, "
                   "not_localized) and by the map they ran against (a scene or a mosaic).",
                   stack=True),
        timeseries("Change detection: objects by class", "reqps",
                   [(f"sum by (class) (rate(sgalign_changes_objects_total[{RATE}]))",
                     "{{class}}")],
                   "Objects classified by changes jobs per second: unchanged, moved, removed, "
                   "added, relabelled.", stack=True),
        timeseries("Retries and dead letters", "reqps",
                   [(f"sum by (kind) (rate(sgalign_tasks_retried_total[{RATE}]))", "retried {{kind}}"),
                    (f"sum by (kind) (rate(sgalign_tasks_dead_lettered_total[{RATE}]))",
                     "dead-lettered {{kind}}")],
                   "Tasks handed back for a retry and tasks moved to the dead-letter list."),
    ]),
    ("Workers", [
        timeseries("Worker slots and running tasks", "short",
                   [("sum by (instance) (sgalign_workers)", "slots {{instance}}"),
                    ("sum by (instance) (sgalign_jobs_in_flight)", "running {{instance}}")],
                   "Per process: task slots and tasks running now."),
        timeseries("Utilisation", "percentunit",
                   [("sum(sgalign_jobs_in_flight) / sum(sgalign_workers)", "running / slots")],
                   "Share of all worker slots that run a task."),
    ]),
    ("API", [
        timeseries("Requests", "reqps",
                   [(f"sum by (rpc, code) (rate(sgalign_requests_total[{RATE}]))", "{{rpc}} {{code}}")],
                   "gRPC and REST (rest.*) requests per second by RPC and status code."),
        timeseries("Request errors", "percentunit",
                   [(f'sum by (rpc) (rate(sgalign_requests_total{{code!="OK"}}[{RATE}]))'
                     f" / sum by (rpc) (rate(sgalign_requests_total[{RATE}]))", "{{rpc}}")],
                   "Share of requests answered with a status other than OK."),
        timeseries("Request latency", "s", quantiles("sgalign_request_duration_seconds", "rpc"),
                   "Request duration by RPC (WaitJob, streams and synchronous calls last as "
                   "long as their job)."),
    ]),
    ("Caches and scenes", [
        timeseries("Embedding cache", "percentunit",
                   [(f"sum(rate(sgalign_embedding_cache_hits_total[{RATE}])) / "
                     f"(sum(rate(sgalign_embedding_cache_hits_total[{RATE}])) + "
                     f"sum(rate(sgalign_embedding_cache_misses_total[{RATE}])))", "hit ratio")],
                   "Share of scenes whose pre-processed features were cached."),
        timeseries("Embedding cache entries", "short",
                   [("sum by (instance) (sgalign_embedding_cache_entries)", "{{instance}}")],
                   "Scenes whose features each process keeps."),
        timeseries("Scene cache", "percentunit",
                   [(f"sum(rate(sgalign_scene_cache_hits_total[{RATE}])) / "
                     f"(sum(rate(sgalign_scene_cache_hits_total[{RATE}])) + "
                     f"sum(rate(sgalign_scene_cache_misses_total[{RATE}])))", "hit ratio")],
                   "Share of task scenes the workers had decoded already."),
        timeseries("Scene store", "bytes",
                   [("max(sgalign_scene_store_bytes)", "bytes")],
                   "Bytes of the stored scenes."),
        timeseries("Scenes uploaded", "reqps",
                   [(f"sum by (created) (rate(sgalign_scenes_uploaded_total[{RATE}]))",
                     "created={{created}}")],
                   "Uploads per second; created=false is a scene stored already."),
    ]),
]


def dashboard():
    panels, y, next_id = [], 0, 1
    for title, row in ROWS:
        panels.append({"type": "row", "title": title, "collapsed": False, "id": next_id,
                       "gridPos": {"h": 1, "w": 24, "x": 0, "y": y}, "panels": []})
        next_id += 1
        y += 1
        width = 4 if row[0]["type"] == "stat" else 8
        height = 4 if width == 4 else 8
        for i, panel in enumerate(row):
            x = (i * width) % 24
            if i and x == 0:
                y += height
            panel = dict(panel, id=next_id,
                         gridPos={"h": height, "w": width, "x": x, "y": y})
            next_id += 1
            panels.append(panel)
        y += height
    return {
        "uid": "sgalign-service",
        "title": "sgalign service",
        "description": "Jobs, queue, workers, API and caches of the sgalign service.",
        "tags": ["sgalign"],
        "timezone": "browser",
        "schemaVersion": 39,
        "version": 1,
        "editable": True,
        "refresh": "30s",
        "time": {"from": "now-6h", "to": "now"},
        "templating": {"list": [{
            "name": "datasource", "label": "Data source", "type": "datasource",
            "query": "prometheus", "current": {"text": "Prometheus", "value": "prometheus"},
        }]},
        "annotations": {"list": []},
        "panels": panels,
    }


def main():
    out = pathlib.Path(__file__).resolve().parent / "dashboards" / "sgalign.json"
    out.write_text(json.dumps(dashboard(), indent=2) + "\n")


if __name__ == "__main__":
    main()
