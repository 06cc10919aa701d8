apiVersion: v1
kind: Service
metadata:
  name: mecanum-sim
spec:
  selector: {app: mecanum-sim}
  ports:
    - {name: http, port: 80, targetPort: http}
