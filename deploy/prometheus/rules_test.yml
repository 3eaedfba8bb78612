# promtool test rules deploy/prometheus/rules_test.yml: each alert fires on the situation it
# names and stays silent on a nearby one that is fine.
rule_files:
  - rules.yml
evaluation_interval: 1m

tests:
  # The queue grows by 10 tasks a minute for 40 minutes (backlog growing); a second process
  # reports the same shared depth.
  - interval: 1m
    input_series:
      - series: 'sgalign_queue_depth{job="sgalign-frontend", instance="frontend:9464"}'
        values: '0+10x40'
      - series: 'sgalign_queue_depth{job="sgalign-worker", instance="worker-1:9464"}'
        values: '0+10x40'
    alert_rule_test:
      - eval_time: 10m
        alertname: SgalignQueueBacklogGrowing
        exp_alerts: []
      - eval_time: 30m
        alertname: SgalignQueueBacklogGrowing
        exp_alerts:
          - exp_labels:
              severity: warning
            exp_annotations:
              summary: "Job queue backlog is growing (300 tasks)"
              description: >-
                More than 50 tasks have been waiting and the queue kept growing for 15 minutes:
                the workers cannot keep up. Add workers (docs/deploy.md, scaling).

  # A deep queue that is draining is not an alert.
  - interval: 1m
    input_series:
      - series: 'sgalign_queue_depth{job="sgalign-frontend", instance="frontend:9464"}'
        values: '500-5x40'
    alert_rule_test:
      - eval_time: 30m
        alertname: SgalignQueueBacklogGrowing
        exp_alerts: []

  # Half of the align jobs fail; register jobs all succeed.
  - interval: 1m
    input_series:
      - series: 'sgalign_jobs_completed_total{job="sgalign-worker", instance="worker-1:9464", kind="align", outcome="failed"}'
        values: '0+6x30'
      - series: 'sgalign_jobs_completed_total{job="sgalign-worker", instance="worker-1:9464", kind="align", outcome="succeeded"}'
        values: '0+6x30'
      - series: 'sgalign_jobs_completed_total{job="sgalign-worker", instance="worker-1:9464", kind="register", outcome="succeeded"}'
        values: '0+6x30'
    alert_rule_test:
      - eval_time: 25m
        alertname: SgalignJobFailureRateHigh
        exp_alerts:
          - exp_labels:
              severity: warning
              kind: align
            exp_annotations:
              summary: "align jobs fail at 50%"
              description: >-
                More than 10% of the align jobs that ended in the last 10 minutes
                failed. The job errors (sgalign jobs get ID) and the worker logs say why.

  # One of two workers stops answering scrapes at minute 3.
  - interval: 1m
    input_series:
      - series: 'up{job="sgalign-worker", instance="worker-1:9464"}'
        values: '1 1 1 0x12'
      - series: 'up{job="sgalign-worker", instance="worker-2:9464"}'
        values: '1x15'
      - series: 'up{job="sgalign-frontend", instance="frontend:9464"}'
        values: '1x15'
    alert_rule_test:
      - eval_time: 4m
        alertname: SgalignWorkerDown
        exp_alerts: []
      - eval_time: 8m
        alertname: SgalignWorkerDown
        exp_alerts:
          - exp_labels:
              severity: warning
              job: sgalign-worker
              instance: worker-1:9464
            exp_annotations:
              summary: "Worker worker-1:9464 does not answer scrapes"
              description: >-
                Its tasks are delivered to other workers after the visibility timeout; check
                the process (OOM kills, crashes).
      - eval_time: 8m
        alertname: SgalignNoWorkers
        exp_alerts: []
      - eval_time: 8m
        alertname: SgalignFrontendDown
        exp_alerts: []

  # Every worker is gone.
  - interval: 1m
    input_series:
      - series: 'up{job="sgalign-worker", instance="worker-1:9464"}'
        values: '1 1 0x12'
      - series: 'up{job="sgalign-frontend", instance="frontend:9464"}'
        values: '1x15'
    alert_rule_test:
      - eval_time: 8m
        alertname: SgalignNoWorkers
        exp_alerts:
          - exp_labels:
              severity: critical
            exp_annotations:
              summary: "No sgalign worker is up: jobs are queued and none runs"

  # SubmitJob answers in 1 to 2.5 s (p99 over a second); WaitJob is slow by design.
  - interval: 1m
    input_series:
      - series: 'sgalign_request_duration_seconds_bucket{job="sgalign-frontend", instance="frontend:9464", rpc="SubmitJob", le="1"}'
        values: '0x30'
      - series: 'sgalign_request_duration_seconds_bucket{job="sgalign-frontend", instance="frontend:9464", rpc="SubmitJob", le="2.5"}'
        values: '0+60x30'
      - series: 'sgalign_request_duration_seconds_bucket{job="sgalign-frontend", instance="frontend:9464", rpc="SubmitJob", le="+Inf"}'
        values: '0+60x30'
      - series: 'sgalign_request_duration_seconds_bucket{job="sgalign-frontend", instance="frontend:9464", rpc="WaitJob", le="1"}'
        values: '0x30'
      - series: 'sgalign_request_duration_seconds_bucket{job="sgalign-frontend", instance="frontend:9464", rpc="WaitJob", le="+Inf"}'
        values: '0+60x30'
    alert_rule_test:
      - eval_time: 20m
        alertname: SgalignRequestLatencyP99High
        exp_alerts:
          - exp_labels:
              severity: warning
              rpc: SubmitJob
            exp_annotations:
              summary: "p99 latency of SubmitJob is 2.485s"
              description: >-
                Calls that answer at once took over a second at the 99th percentile for 10
                minutes: check Redis latency and the front ends' CPU.

  # A task reaches the delivery limit.
  - interval: 1m
    input_series:
      - series: 'sgalign_tasks_dead_lettered_total{job="sgalign-worker", instance="worker-1:9464", kind="mosaic_pair"}'
        values: '0 0 0 1 1 1 1 1 1 1'
    alert_rule_test:
      - eval_time: 5m
        alertname: SgalignTasksDeadLettered
        exp_alerts:
          - exp_labels:
              severity: warning
              kind: mosaic_pair
            exp_annotations:
              summary: "mosaic_pair tasks reached the delivery limit"
              description: >-
                Tasks were delivered --max-deliveries times without finishing (workers crashing
                or killed on them) and moved to the dead-letter stream; their jobs failed with
                ABORTED.
