# Prometheus for deploy/compose.yaml: the front end and every worker replica on their
# metrics port (9464). Workers are found by the service name, which resolves to every replica.
global:
  scrape_interval: 15s
  evaluation_interval: 15s

rule_files:
  - rules.yml

scrape_configs:
  - job_name: sgalign-frontend
    static_configs:
      - targets: ["frontend:9464"]

  - job_name: sgalign-worker
    dns_sd_configs:
      - names: ["worker"]
        type: A
        port: 9464
        refresh_interval: 15s
