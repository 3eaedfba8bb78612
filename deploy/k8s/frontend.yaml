# The front end: gRPC (50051) and REST (8080) API, /metrics /healthz /readyz on 9464. It runs
# no workers (SGALIGN_WORKERS=0); the worker Deployment takes the jobs from Redis.
# Authentication: the bearer tokens of the Secret sgalign-secrets (key api-tokens, one a line).
apiVersion: v1
kind: Service
metadata:
  name: sgalign
  labels:
    app.kubernetes.io/name: sgalign
    app.kubernetes.io/component: frontend
spec:
  type: ClusterIP
  selector:
    app.kubernetes.io/name: sgalign
    app.kubernetes.io/component: frontend
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      appProtocol: kubernetes.io/h2c
    - name: http
      port: 8080
      targetPort: http
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: sgalign-frontend
  labels:
    app.kubernetes.io/name: sgalign
    app.kubernetes.io/component: frontend
spec:
  replicas: 2
  revisionHistoryLimit: 5
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: sgalign
      app.kubernetes.io/component: frontend
  template:
    metadata:
      labels:
        app.kubernetes.io/name: sgalign
        app.kubernetes.io/component: frontend
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      automountServiceAccountToken: false
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: sgalign
              app.kubernetes.io/component: frontend
      containers:
        - name: frontend
          image: sgalign
          imagePullPolicy: IfNotPresent
          args: ["server"]
          envFrom:
            - configMapRef:
                name: sgalign-config
          env:
            - name: REDIS_PASSWORD
              valueFrom:
                secretKeyRef:
                  name: sgalign-secrets
                  key: redis-password
            - name: SGALIGN_REDIS
              value: redis://:$(REDIS_PASSWORD)@$(REDIS_HOST):$(REDIS_PORT)/0
            - name: SGALIGN_WORKERS
              value: "0"
            - name: SGALIGN_TOKEN_FILE
              value: /etc/sgalign/secrets/api-tokens
            - name: SGALIGN_LISTEN
              value: 0.0.0.0:50051
            - name: SGALIGN_REST_LISTEN
              value: 0.0.0.0:8080
            - name: SGALIGN_METRICS_LISTEN
              value: 0.0.0.0:9464
          ports:
            - name: grpc
              containerPort: 50051
            - name: http
              containerPort: 8080
            - name: metrics
              containerPort: 9464
          livenessProbe:
            httpGet:
              path: /healthz
              port: metrics
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          readinessProbe:
            httpGet:
              path: /readyz
              port: metrics
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          resources:
            requests:
              cpu: 250m
              memory: 256Mi
            limits:
              cpu: "1"
              memory: 1Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: secrets
              mountPath: /etc/sgalign/secrets
              readOnly: true
            - name: tmp
              mountPath: /tmp
      volumes:
        - name: secrets
          secret:
            secretName: sgalign-secrets
            items:
              - key: api-tokens
                path: api-tokens
        - name: tmp
          emptyDir:
            sizeLimit: 64Mi
