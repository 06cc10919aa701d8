# mecanum-sim on Kubernetes: kubectl apply -f docker/k8s/ (docs/deployment.md)
# Build docker/Dockerfile, tag it with the release (CMakeLists.txt's VERSION),
# push it to your registry and put its name below.  The tag is immutable,
# so IfNotPresent never runs a stale image; a mutable tag needs Always.
# Needs the Secret mecanum-redis-auth (keys password, url): see redis.yaml.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: mecanum-sim
  labels: {app: mecanum-sim}
spec:
  replicas: 2
  selector:
    matchLabels: {app: mecanum-sim}
  template:
    metadata:
      labels: {app: mecanum-sim}
    spec:
      terminationGracePeriodSeconds: 20   # > MECANUM_GRACE: in-flight work finishes
      automountServiceAccountToken: false # it never calls the API server
      securityContext:                    # Pod Security "restricted"
        runAsNonRoot: true
        runAsUser: 10001                  # the image's user mecanum
        runAsGroup: 10001
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: mecanum-sim
          image: mecanum-sim:0.1.0
          imagePullPolicy: IfNotPresent
          ports:
            - {name: http, containerPort: 8080}
          env:
            - {name: MECANUM_WORKERS, value: "2"}
            - {name: MECANUM_GRACE, value: "10"}
            - name: MECANUM_SERVED_BY
              valueFrom: {fieldRef: {fieldPath: metadata.name}}
            # The ingress controller's pods: their X-Forwarded-For names
            # the client (docs/server.md, "Who a client is").  Narrow it to
            # your cluster's pod CIDR; network-policy.yaml lets only the
            # controller's namespace reach these pods, so no other pod can
            # claim to be a proxy.
            - {name: MECANUM_TRUSTED_PROXY, value: "10.0.0.0/8"}
            # sweep jobs shared by every pod: redis://:PASSWORD@mecanum-redis:6379/0
            # from the Secret (redis.yaml), or a managed Redis's URL there
            - name: MECANUM_REDIS
              valueFrom: {secretKeyRef: {name: mecanum-redis-auth, key: url}}
          resources:
            requests: {cpu: "1", memory: 256Mi}
            limits: {cpu: "2", memory: 2Gi}
          readinessProbe:    # 503 once SIGTERM came: the Service stops sending
            httpGet: {path: /readyz, port: http}
            periodSeconds: 5
          livenessProbe:     # 200 while the server answers: restarted if it stops
            httpGet: {path: /healthz, port: http}
            periodSeconds: 10
            failureThreshold: 3
          lifecycle:
            preStop:   # let the Service drop the pod before SIGTERM closes the socket
              exec: {command: ["/bin/sleep", "3"]}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true     # it writes nowhere
            capabilities: {drop: ["ALL"]}
