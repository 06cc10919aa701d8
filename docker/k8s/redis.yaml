# Redis for sweep jobs shared by the mecanum-sim pods (issue 16): one pod of
# Debian's redis-server (the image from docker/redis.Dockerfile), its
# append-only file on a persistent volume, a password, and reachable only by
# the pods of mecanum-sim (network-policy.yaml).
#
# The password, and the URL the pods use, in one Secret (hex: no character
# that a URL would need escaped):
#   pw=$(openssl rand -hex 32)
#   kubectl create secret generic mecanum-redis-auth \
#     --from-literal=password="$pw" --from-literal=url="redis://:$pw@mecanum-redis:6379/0"
#
# A managed Redis instead (any Redis >= 6.2 with streams and Lua; not Redis
# Cluster): skip this file and put its redis://user:password@host:port/db in
# the Secret's url (TLS, rediss://, is not built in: keep it private).
apiVersion: v1
kind: Service
metadata:
  name: mecanum-redis
  labels: {app: mecanum-redis}
spec:
  selector: {app: mecanum-redis}
  ports:
    - {name: redis, port: 6379, targetPort: redis}
---
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: mecanum-redis-data
spec:
  accessModes: [ReadWriteOnce]
  resources:
    requests: {storage: 1Gi}
---
# A Deployment of one pod that is stopped before its successor starts
# (Recreate): one primary, one consistent stream of jobs, one writer of the
# volume.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: mecanum-redis
  labels: {app: mecanum-redis}
spec:
  replicas: 1
  strategy: {type: Recreate}
  selector:
    matchLabels: {app: mecanum-redis}
  template:
    metadata:
      labels: {app: mecanum-redis}
    spec:
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10002    # the image's user and group redis (docker/redis.Dockerfile)
        runAsGroup: 10002
        fsGroup: 10002      # owns the volume
        seccompProfile: {type: RuntimeDefault}
      containers:
        - name: redis
          image: mecanum-sim-redis:0.1.0
          imagePullPolicy: IfNotPresent
          # The password reaches redis-server as configuration on its
          # standard input (a here-document: a pipe, no file), not on its
          # command line.  --protected-mode yes: with a password set it
          # admits every address that knows it, and none without.  Bound to
          # the pod's own interfaces (loopback and the pod's address).
          # maxmemory below the container's limit, noeviction: a full Redis
          # refuses writes rather than being OOM-killed or dropping keys.
          command: ["/bin/sh", "-c"]
          args:
            - |
              exec redis-server - --bind 0.0.0.0 --protected-mode yes --dir /data \
                --appendonly yes --appendfsync everysec --save "" \
                --maxmemory 256mb --maxmemory-policy noeviction <<EOF
              requirepass $REDIS_PASSWORD
              EOF
          env:
            - name: REDIS_PASSWORD
              valueFrom: {secretKeyRef: {name: mecanum-redis-auth, key: password}}
            - name: REDISCLI_AUTH      # redis-cli's password, for the probe
              valueFrom: {secretKeyRef: {name: mecanum-redis-auth, key: password}}
          ports:
            - {name: redis, containerPort: 6379}
          resources:
            requests: {cpu: 100m, memory: 128Mi}
            limits: {cpu: "1", memory: 512Mi}
          readinessProbe:
            exec: {command: ["redis-cli", "ping"]}
            periodSeconds: 5
          livenessProbe:
            tcpSocket: {port: redis}
            periodSeconds: 10
          volumeMounts:
            - {name: data, mountPath: /data}   # the only place it writes
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: ["ALL"]}
      volumes:
        - name: data
          persistentVolumeClaim: {claimName: mecanum-redis-data}
