# The sgalign service on Kubernetes: kubectl apply -k deploy/k8s (docs/deploy.md).
# Create the Secret first (it is not in the repository):
#   kubectl -n sgalign create secret generic sgalign-secrets \
#     --from-file=api-tokens=./tokens --from-literal=redis-password="$(openssl rand -hex 24)"
# The image: kustomize edit set image sgalign=REGISTRY/sgalign:TAG
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: sgalign
labels:
  - pairs:
      app.kubernetes.io/part-of: sgalign
    includeSelectors: false
resources:
  - namespace.yaml
  - configmap.yaml
  - redis.yaml
  - frontend.yaml
  - worker.yaml
  - autoscaling.yaml
  - disruption-budgets.yaml
  - network-policies.yaml
images:
  - name: sgalign
    newTag: 0.1.0
