# Settings shared by the front end and the workers (every flag --name is SGALIGN_<NAME>;
# docs/deploy.md lists them). The workers write results, so the TTLs must agree.
apiVersion: v1
kind: ConfigMap
metadata:
  name: sgalign-config
data:
  SGALIGN_LOG_LEVEL: info
  SGALIGN_VISIBILITY_TIMEOUT_S: "60"
  SGALIGN_DRAIN_TIMEOUT_S: "30"
  SGALIGN_MAX_DELIVERIES: "5"
  SGALIGN_RESULT_TTL_S: "86400"
  SGALIGN_SCENE_TTL_S: "86400"
  # Redis (sgalign-redis-0 of the StatefulSet, through its headless Service).
  REDIS_HOST: sgalign-redis-0.sgalign-redis
  REDIS_PORT: "6379"
