# Redis answers only the service's own pods; the front end's API is open to the cluster (put
# an ingress or a load balancer in front of the Service sgalign, with TLS).
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: sgalign-redis
spec:
  podSelector:
    matchLabels:
      app.kubernetes.io/name: sgalign
      app.kubernetes.io/component: redis
  policyTypes: ["Ingress"]
  ingress:
    - from:
        - podSelector:
            matchExpressions:
              - key: app.kubernetes.io/component
                operator: In
                values: ["frontend", "worker"]
      ports:
        - port: 6379
          protocol: TCP
