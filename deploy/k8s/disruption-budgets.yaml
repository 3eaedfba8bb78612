# Voluntary disruptions (node drains, upgrades) keep one front end serving and take workers
# one at a time (each hands its running tasks back before it goes).
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: sgalign-frontend
spec:
  minAvailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: sgalign
      app.kubernetes.io/component: frontend
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: sgalign-worker
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: sgalign
      app.kubernetes.io/component: worker
