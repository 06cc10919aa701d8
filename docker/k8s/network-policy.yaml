# Who may connect to what (enforced only by a CNI plugin that implements
# NetworkPolicy: Calico, Cilium, ...; podman ignores it).
# The pods of mecanum-sim: only the ingress controller's namespace (set its
# name), which also makes MECANUM_TRUSTED_PROXY sound: no other pod can
# send them an X-Forwarded-For.  (A Prometheus scraping /metrics needs a
# rule of its own here.)
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: mecanum-sim
spec:
  podSelector:
    matchLabels: {app: mecanum-sim}
  policyTypes: [Ingress]
  ingress:
    - from:
        - namespaceSelector:
            matchLabels: {kubernetes.io/metadata.name: ingress-nginx}
      ports:
        - {protocol: TCP, port: 8080}
---
# Redis: only the pods of mecanum-sim, on its port.  A notebook server or any
# other pod in the namespace cannot reach it (nor guess at its password).
apiVersion: networking.k8s.io/v1
kind: NetworkPolicy
metadata:
  name: mecanum-redis
spec:
  podSelector:
    matchLabels: {app: mecanum-redis}
  policyTypes: [Ingress]
  ingress:
    - from:
        - podSelector:
            matchLabels: {app: mecanum-sim}
      ports:
        - {protocol: TCP, port: 6379}
