# The edge on a real cluster, for ingress-nginx (set your host and class).
# It must not resend a POST whose answer was lost: a sweep job would be made
# twice (docker/nginx.conf explains).  "error timeout" is ingress-nginx's
# default; it is spelled out so that nobody adds non_idempotent here.
# The security headers of docker/nginx.conf are the controller's to add
# (its add-headers ConfigMap); they are not set per Ingress.
apiVersion: networking.k8s.io/v1
kind: Ingress
metadata:
  name: mecanum-sim
  annotations:
    nginx.ingress.kubernetes.io/proxy-next-upstream: "error timeout"
    nginx.ingress.kubernetes.io/proxy-next-upstream-tries: "3"
    nginx.ingress.kubernetes.io/proxy-body-size: "1m"      # the server's own limit
    nginx.ingress.kubernetes.io/proxy-read-timeout: "60"   # > the 30 s simulation deadline
spec:
  ingressClassName: nginx
  rules:
    - host: mecanum.example.org
      http:
        paths:
          - path: /
            pathType: Prefix
            backend:
              service: {name: mecanum-sim, port: {name: http}}
