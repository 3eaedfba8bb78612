# Optional: scale the workers on the queue instead of CPU, with KEDA (keda.sh, installed
# separately) and its Redis Streams scaler. The queue is the stream `sgalign:queue` with the
# consumer group `workers` (docs/redis-backend.md); its length counts ready and running
# tasks. KEDA then owns the worker HorizontalPodAutoscaler, so delete autoscaling.yaml's:
#   kubectl -n sgalign delete hpa sgalign-worker
#   kubectl apply -f deploy/k8s/optional/keda-redis-streams.yaml
apiVersion: keda.sh/v1alpha1
kind: TriggerAuthentication
metadata:
  name: sgalign-redis
  namespace: sgalign
spec:
  secretTargetRef:
    - parameter: password
      name: sgalign-secrets
      key: redis-password
---
apiVersion: keda.sh/v1alpha1
kind: ScaledObject
metadata:
  name: sgalign-worker
  namespace: sgalign
spec:
  scaleTargetRef:
    name: sgalign-worker
  minReplicaCount: 1
  maxReplicaCount: 20
  pollingInterval: 15
  cooldownPeriod: 300
  triggers:
    - type: redis-streams
      metadata:
        address: sgalign-redis-0.sgalign-redis.sgalign.svc:6379
        stream: "sgalign:queue"
        consumerGroup: workers
        # Tasks per worker replica (2 slots each): one replica more for every 4 queued tasks.
        streamLength: "4"
      authenticationRef:
        name: sgalign-redis
