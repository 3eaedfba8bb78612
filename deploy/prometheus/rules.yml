# Recording and alert rules of the sgalign service (metrics: service/metrics/service_metrics.h).
# Jobs: sgalign-frontend and sgalign-worker (prometheus-compose.yml, prometheus-k8s.yml).
# Every process reports the same shared queue gauges, so they are taken with max().
# Unit tests: rules_test.yml (promtool test rules deploy/prometheus/rules_test.yml).
groups:
  - name: sgalign
    rules:
      - record: sgalign:queue_depth:max
        expr: max(sgalign_queue_depth)
      - record: sgalign:queue_in_flight:max
        expr: max(sgalign_queue_in_flight)
      - record: sgalign:jobs_submitted:rate5m
        expr: sum by (kind) (rate(sgalign_jobs_submitted_total[5m]))
      - record: sgalign:jobs_completed:rate5m
        expr: sum by (kind, outcome) (rate(sgalign_jobs_completed_total[5m]))
      - record: sgalign:job_failure_ratio:rate10m
        expr: |
          sum by (kind) (rate(sgalign_jobs_completed_total{outcome="failed"}[10m]))
            / sum by (kind) (rate(sgalign_jobs_completed_total[10m]))
      # API calls that answer at once (not WaitJob, StreamJobProgress or the synchronous
      # Align / CheckOverlap / Register, which last as long as their job).
      - record: sgalign:request_duration_seconds:p99_5m
        expr: |
          histogram_quantile(0.99, sum by (le, rpc) (rate(sgalign_request_duration_seconds_bucket{
            rpc=~"(rest\\.)?(UploadScene|GetScene|SubmitJob|GetJob|CancelJob|ListJobs)"}[5m])))
      - record: sgalign:job_queue_wait_seconds:p99_5m
        expr: |
          histogram_quantile(0.99,
            sum by (le, kind) (rate(sgalign_job_queue_wait_seconds_bucket[5m])))
      - record: sgalign:job_run_seconds:p99_5m
        expr: |
          histogram_quantile(0.99, sum by (le, kind) (rate(sgalign_job_run_seconds_bucket[5m])))
      - record: sgalign:worker_slots:sum
        expr: sum(sgalign_workers{job="sgalign-worker"})


      # Alerts, in the same group as the recorded series they read, so that they see this
      # evaluation's values.
      - alert: SgalignQueueBacklogGrowing
        expr: sgalign:queue_depth:max > 50 and deriv(sgalign:queue_depth:max[15m]) > 0
        for: 15m
        labels:
          severity: warning
        annotations:
          summary: "Job queue backlog is growing ({{ $value }} tasks)"
          description: >-
            More than 50 tasks have been waiting and the queue kept growing for 15 minutes:
            the workers cannot keep up. Add workers (docs/deploy.md, scaling).

      - alert: SgalignJobFailureRateHigh
        expr: >-
          sgalign:job_failure_ratio:rate10m > 0.1
          and sum by (kind) (rate(sgalign_jobs_completed_total[10m])) > 0.01
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.kind }} jobs fail at {{ $value | humanizePercentage }}"
          description: >-
            More than 10% of the {{ $labels.kind }} jobs that ended in the last 10 minutes
            failed. The job errors (sgalign jobs get ID) and the worker logs say why.

      - alert: SgalignTasksDeadLettered
        expr: sum by (kind) (increase(sgalign_tasks_dead_lettered_total[15m])) > 0
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.kind }} tasks reached the delivery limit"
          description: >-
            Tasks were delivered --max-deliveries times without finishing (workers crashing
            or killed on them) and moved to the dead-letter stream; their jobs failed with
            ABORTED.

      - alert: SgalignWorkerDown
        expr: up{job="sgalign-worker"} == 0
        for: 2m
        labels:
          severity: warning
        annotations:
          summary: "Worker {{ $labels.instance }} does not answer scrapes"
          description: >-
            Its tasks are delivered to other workers after the visibility timeout; check
            the process (OOM kills, crashes).

      - alert: SgalignNoWorkers
        expr: absent(up{job="sgalign-worker"} == 1)
        for: 2m
        labels:
          severity: critical
        annotations:
          summary: "No sgalign worker is up: jobs are queued and none runs"

      - alert: SgalignFrontendDown
        expr: up{job="sgalign-frontend"} == 0
        for: 2m
        labels:
          severity: critical
        annotations:
          summary: "Front end {{ $labels.instance }} does not answer scrapes"

      - alert: SgalignRequestLatencyP99High
        expr: sgalign:request_duration_seconds:p99_5m > 1
        for: 10m
        labels:
          severity: warning
        annotations:
          summary: "p99 latency of {{ $labels.rpc }} is {{ $value | humanizeDuration }}"
          description: >-
            Calls that answer at once took over a second at the 99th percentile for 10
            minutes: check Redis latency and the front ends' CPU.

      - alert: SgalignQueueWaitP99High
        expr: sgalign:job_queue_wait_seconds:p99_5m > 300
        for: 15m
        labels:
          severity: warning
        annotations:
          summary: "{{ $labels.kind }} tasks wait {{ $value | humanizeDuration }} (p99)"
