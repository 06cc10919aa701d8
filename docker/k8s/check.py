#!/usr/bin/python3
"""Offline check of docker/k8s/ (no cluster, no kubeconform): the lock-down
of every pod (Pod Security "restricted" and ours), versioned images, and
that the objects podman cannot play refer to what exists: Service,
PodDisruptionBudget and NetworkPolicy selectors to pod labels, target and
probe ports to named container ports, the HPA to a Deployment, the Ingress
to a Service port, volumes to claims.  Usage: check.py VERSION FILE...
Prints every problem; exits 1 if there is one.  Debian's python3-yaml."""
import sys
import yaml

version, files = sys.argv[1], sys.argv[2:]
docs = [d for f in files for d in yaml.safe_load_all(open(f)) if d]
by_kind = {}
for d in docs:
    by_kind.setdefault(d["kind"], {})[d["metadata"]["name"]] = d
problems = []


def need(ok, what):
    if not ok:
        problems.append(what)


def matches(selector, labels):
    return bool(selector) and all(labels.get(k) == v for k, v in selector.items())


pods = {}  # Deployment name -> (labels, {port name: number})
for name, dep in by_kind.get("Deployment", {}).items():
    tmpl = dep["spec"]["template"]
    spec, labels = tmpl["spec"], tmpl["metadata"]["labels"]
    need(matches(dep["spec"]["selector"]["matchLabels"], labels), f"{name}: selector does not match its pods")
    psc = spec.get("securityContext", {})
    need(psc.get("runAsNonRoot") is True, f"{name}: runAsNonRoot")
    need(psc.get("runAsUser", 0) > 0 and psc.get("runAsGroup", 0) > 0, f"{name}: runAsUser/runAsGroup")
    need(psc.get("seccompProfile", {}).get("type") == "RuntimeDefault", f"{name}: seccompProfile RuntimeDefault")
    need(spec.get("automountServiceAccountToken") is False, f"{name}: a service-account token")
    ports, volumes = {}, {v["name"]: v for v in spec.get("volumes", [])}
    for c in spec["containers"]:
        where = f"{name}/{c['name']}"
        sc = c.get("securityContext", {})
        need(sc.get("allowPrivilegeEscalation") is False, f"{where}: allowPrivilegeEscalation")
        need(sc.get("readOnlyRootFilesystem") is True, f"{where}: readOnlyRootFilesystem")
        need(sc.get("capabilities", {}).get("drop") == ["ALL"], f"{where}: capabilities drop ALL")
        need(c["image"].rsplit(":", 1)[-1] == version, f"{where}: image {c['image']} is not tagged {version}")
        need(c.get("imagePullPolicy") in ("IfNotPresent", "Always"), f"{where}: imagePullPolicy")
        need("requests" in c.get("resources", {}) and "limits" in c["resources"], f"{where}: resources")
        ports.update({p["name"]: p["containerPort"] for p in c.get("ports", [])})
        for m in c.get("volumeMounts", []):
            need(m["name"] in volumes, f"{where}: mounts undeclared volume {m['name']}")
        for probe in ("readinessProbe", "livenessProbe"):
            check = c.get(probe, {}).get("httpGet") or c.get(probe, {}).get("tcpSocket")
            if check:
                need(check["port"] in ports or isinstance(check["port"], int), f"{where}: {probe} port {check['port']}")
        if c["name"] == "mecanum-sim":
            need(c.get("readinessProbe", {}).get("httpGet", {}).get("path") == "/readyz", f"{where}: readiness /readyz")
            need(c.get("livenessProbe", {}).get("httpGet", {}).get("path") == "/healthz", f"{where}: liveness /healthz")
    for v in volumes.values():
        claim = v.get("persistentVolumeClaim", {}).get("claimName")
        need(claim is None or claim in by_kind.get("PersistentVolumeClaim", {}), f"{name}: no claim {claim}")
    pods[name] = (labels, ports)


def pods_of(selector):
    return [ports for labels, ports in pods.values() if matches(selector, labels)]


for name, svc in by_kind.get("Service", {}).items():
    targets = pods_of(svc["spec"]["selector"])
    need(targets, f"Service {name}: selects no pod")
    for p in svc["spec"]["ports"]:
        need(all(p["targetPort"] in t for t in targets), f"Service {name}: no container port {p['targetPort']}")
for name, pdb in by_kind.get("PodDisruptionBudget", {}).items():
    need(pods_of(pdb["spec"]["selector"]["matchLabels"]), f"PodDisruptionBudget {name}: selects no pod")
for name, np in by_kind.get("NetworkPolicy", {}).items():
    targets = pods_of(np["spec"]["podSelector"]["matchLabels"])
    need(targets, f"NetworkPolicy {name}: selects no pod")
    for rule in np["spec"].get("ingress", []):
        for peer in rule.get("from", []):
            if "podSelector" in peer:
                need(pods_of(peer["podSelector"]["matchLabels"]), f"NetworkPolicy {name}: a peer selects no pod")
        for p in rule.get("ports", []):
            need(all(p["port"] in t.values() for t in targets), f"NetworkPolicy {name}: no container port {p['port']}")
for name, hpa in by_kind.get("HorizontalPodAutoscaler", {}).items():
    need(hpa["spec"]["scaleTargetRef"]["name"] in pods, f"HPA {name}: no Deployment to scale")
for name, ing in by_kind.get("Ingress", {}).items():
    for rule in ing["spec"]["rules"]:
        for path in rule["http"]["paths"]:
            svc = by_kind.get("Service", {}).get(path["backend"]["service"]["name"])
            port = path["backend"]["service"]["port"].get("name")
            need(svc and port in [p["name"] for p in svc["spec"]["ports"]], f"Ingress {name}: no Service port {port}")
for p in problems:
    print("docker/k8s:", p)
print(f"docker/k8s: {len(docs)} objects, {len(problems)} problems")
sys.exit(1 if problems else 0)
