#!/usr/bin/env bash
# Checks the deployment files without a cluster or a container engine:
#   yamllint on every YAML file of deploy/ (deploy/yamllint.yaml);
#   deploy/k8s: rendered with `kubectl kustomize`, then every object checked against the
#     Kubernetes API types and the project's pod rules (deploy/lib/validate_k8s.py);
#   Prometheus: promtool check config / check rules, and the alert rule unit tests;
#   Grafana: the dashboard is what deploy/grafana/make_dashboard.py writes, and every metric
#     that service/metrics/service_metrics.cpp defines has a panel;
#   compose.yaml: what podman-compose would run (a stand-in podman records the commands);
#   deploy/lib/podman-env.sh: the Debian mirror its base image is built from, chosen from
#     SGALIGN_DEBIAN_MIRROR or the apt sources, and a failure without either
#     (deploy/lib/test-podman-env.sh, on apt sources of a temporary folder).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
"$root/deploy/install-deps.sh"
py=/usr/bin/python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

echo "== yamllint"
yamllint -c deploy/yamllint.yaml deploy/

echo "== kubernetes manifests"
kubectl kustomize deploy/k8s >"$tmp/k8s.yaml"
$py deploy/lib/validate_k8s.py "$tmp/k8s.yaml"
$py deploy/lib/validate_k8s.py --allow-unknown-kinds --no-rules deploy/k8s/optional/*.yaml

echo "== prometheus"
(cd deploy/prometheus && promtool check config prometheus-compose.yml)
# Debian's Prometheus is built without Kubernetes service discovery; where promtool cannot
# read kubernetes_sd_configs, the Kubernetes scrape file is checked by yamllint only.
if (cd deploy/prometheus && promtool check config prometheus-k8s.yml) >"$tmp/promtool.log" 2>&1; then
  cat "$tmp/promtool.log"
elif grep -q 'field kubernetes_sd_configs not found' "$tmp/promtool.log"; then
  echo "prometheus-k8s.yml: this promtool has no Kubernetes discovery; checked by yamllint only"
else
  cat "$tmp/promtool.log"
  exit 1
fi
promtool check rules deploy/prometheus/rules.yml
(cd deploy/prometheus && promtool test rules rules_test.yml)

echo "== grafana dashboard"
cp deploy/grafana/dashboards/sgalign.json "$tmp/committed.json"
$py deploy/grafana/make_dashboard.py
if ! cmp -s deploy/grafana/dashboards/sgalign.json "$tmp/committed.json"; then
  cp "$tmp/committed.json" deploy/grafana/dashboards/sgalign.json
  echo "deploy/grafana/dashboards/sgalign.json differs from make_dashboard.py's output" >&2
  exit 1
fi
missing=0
for metric in $(grep -o 'Name("sgalign_[a-z_]*")' service/metrics/service_metrics.cpp |
                sed 's/Name("\(.*\)")/\1/' | sort -u); do
  if ! grep -q "$metric" deploy/grafana/dashboards/sgalign.json; then
    echo "no dashboard panel shows $metric" >&2
    missing=1
  fi
done
[ "$missing" = 0 ]
echo "every service metric has a panel ($(grep -c 'Name("sgalign_' service/metrics/service_metrics.cpp) metrics)"

echo "== compose"
# podman-compose 1.0.3 (Debian 12) has no `config`: it runs `up` against a stand-in podman that
# records the commands it is given, so nothing is started and no network or volume is made.
cat >"$tmp/podman" <<'STUB'
#!/bin/sh
echo "podman $*" >>"$FAKE_PODMAN_LOG"
case "$1" in --version | version) echo "podman version 4.3.1" ;; esac
# Each container's health check command, as the one argument podman gets.
name="" next=""
for arg in "$@"; do
  case $next in name) name=$arg ;; health) echo "$name $arg" >>"$FAKE_PODMAN_LOG.health" ;; esac
  next=""
  case $arg in --name=*) name=${arg#--name=} ;; --name) next=name ;; --healthcheck-command) next=health ;; esac
done
exit 0
STUB
chmod +x "$tmp/podman"
FAKE_PODMAN_LOG=$tmp/compose.log GRAFANA_ADMIN_PASSWORD=check \
  podman-compose --podman-path "$tmp/podman" -f deploy/compose.yaml up -d >"$tmp/compose.out" 2>&1 ||
  { cat "$tmp/compose.out"; exit 1; }
for name in redis_1 frontend_1 worker_1 worker_2 prometheus_1 grafana_1; do
  grep -q -- "podman run --name=deploy_$name " "$tmp/compose.log" ||
    { echo "compose: podman-compose would not start $name" >&2; exit 1; }
done
runs=$(grep -c '^podman run' "$tmp/compose.log")
[ "$runs" = 6 ] || { echo "compose: $runs containers instead of 6" >&2; exit 1; }
if grep '^podman run' "$tmp/compose.log" | grep -E 'deploy_(frontend|worker)_' | grep -vq -- '--read-only'; then
  echo "compose: an sgalign container without a read-only root" >&2
  exit 1
fi
# The health checks as podman would run them: a shell command line (podman-compose wraps it in
# `/bin/sh -c '...'`) that runs the probe with its path as a separate word.
for name in frontend_1 worker_1 worker_2; do
  grep -qx "deploy_$name /bin/sh -c 'sgalign-healthcheck /readyz'" "$tmp/compose.log.health" ||
    { echo "compose: $name has no health check 'sgalign-healthcheck /readyz'" >&2;
      cat "$tmp/compose.log.health" >&2; exit 1; }
done
grep -qx "deploy_redis_1 /bin/sh -c 'redis-cli ping'" "$tmp/compose.log.health" ||
  { echo "compose: redis has no health check 'redis-cli ping'" >&2; exit 1; }
echo "compose.yaml: podman-compose would start redis, frontend, 2 workers, prometheus, grafana"

echo "== podman-env mirror selection"
bash deploy/lib/test-podman-env.sh
echo "deploy manifests: all checks passed"
