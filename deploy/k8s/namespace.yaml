apiVersion: v1
kind: Namespace
metadata:
  name: sgalign
  labels:
    # The restricted Pod Security Standard: non-root, no privilege escalation, no capabilities.
    pod-security.kubernetes.io/enforce: restricted
