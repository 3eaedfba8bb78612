# Loads the sgalign dashboard (deploy/grafana/dashboards, mounted at /etc/grafana/dashboards).
apiVersion: 1
providers:
  - name: sgalign
    folder: sgalign
    type: file
    disableDeletion: true
    allowUiUpdates: false
    options:
      path: /etc/grafana/dashboards
