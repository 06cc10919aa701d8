apiVersion: v1
kind: Service
metadata:
  name: mecanum-sim
  labels: {app: mecanum-sim}
spec:
  selector: {app: mecanum-sim}
  ports:
    - {name: http, port: 80, targetPort: http}
---
# Voluntary evictions (a node drain, a cluster upgrade) keep one pod serving;
# MECANUM_GRACE lets the evicted one finish its in-flight work.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: mecanum-sim
spec:
  minAvailable: 1
  selector:
    matchLabels: {app: mecanum-sim}
