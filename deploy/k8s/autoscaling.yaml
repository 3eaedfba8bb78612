# Workers scaled on CPU: a busy worker uses its CPUs fully, so average utilisation tracks the
# load. For scaling on queue depth instead (and to zero), use optional/keda-redis-streams.yaml
# and delete this HorizontalPodAutoscaler (KEDA makes its own).
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: sgalign-worker
  labels:
    app.kubernetes.io/name: sgalign
    app.kubernetes.io/component: worker
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: sgalign-worker
  minReplicas: 2
  maxReplicas: 20
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleUp:
      stabilizationWindowSeconds: 30
      policies:
        - type: Pods
          value: 4
          periodSeconds: 60
    scaleDown:
      # Slowly: a worker that goes hands its running tasks back.
      stabilizationWindowSeconds: 300
      policies:
        - type: Pods
          value: 1
          periodSeconds: 60
