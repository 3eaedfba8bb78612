# yamllint configuration of deploy/ (deploy/check-manifests.sh). Rule-test series are long
# label sets on one line, hence the line length.
extends: default
rules:
  line-length:
    max: 140
  document-start: disable
  truthy:
    check-keys: false
