#!/usr/bin/env python3
"""Renders the Kubernetes base in docker/k8s with `kubectl kustomize` (offline, no cluster) and
checks the invariants a deployment relies on:

  * no plaintext gRPC listener off loopback: every server container that listens on a
    non-loopback address has --tls-cert, --tls-key and --auth-tokens, and nothing says --insecure;
  * every credential file a container is given (server certificate, key, token file, the CA the
    probes and the trainer verify with) lies in a read-only mounted Secret that the render
    contains and that has that key;
  * readiness and liveness probes ask the gRPC health service over TLS on the gRPC port (an exec
    of `lander-client ... health`: Kubernetes' native grpc probe cannot do TLS);
  * the Service the trainer dials is headless, selects the server pods and exposes their grpc and
    metrics ports; the trainer dials it by DNS with its CA and a token from a file;
  * Prometheus annotations point at metrics ports that are bound to all addresses;
  * a zero-loss rolling update (issue 17): the pod's terminationGracePeriodSeconds exceeds the
    server's drain timeout (--grace-period, default 5 s) plus any preStop sleep, readiness
    fails at the first NOT_SERVING answer (failureThreshold 1), rolling updates never take a
    ready pod down first (maxUnavailable 0), and a PodDisruptionBudget selecting the server
    pods lets at most one be evicted at a time;
  * the generated Secrets hold what docker/pki/stack-pki.sh made: the trainer's CA verifies the
    server certificate for the Service's name, and the server's token file has the digest of the
    trainer's token;
  * no private key or certificate is committed beside the manifests.

The secretGenerator's input files are made fresh by stack-pki.sh in a temporary copy of the base.
The checker is then run on deliberately broken copies of the render, each of which it must
reject, so a check that cannot fail does not pass silently.

Usage: k8s_manifests_test.py SOURCE_DIR   (kubectl from $LANDER_KUBECTL or PATH)
"""

import base64
import copy
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile

import yaml

SERVER = "lander-server"
TRAINER = "lander-trainer"
LOOPBACK = ("127.", "localhost", "[::1]", "unix:")
CREDENTIAL_FLAGS = ("--tls-cert", "--tls-key", "--tls-client-ca", "--auth-tokens", "--tls-ca",
                    "--token-file")


def parse_args(args):
    """{flag: value} of a container's args ("--flag=value", "--flag value" or a bare flag)."""
    out, i = {}, 0
    while i < len(args):
        a = str(args[i])
        if a.startswith("--") and "=" in a:
            k, v = a.split("=", 1)
            out[k] = v
        elif a.startswith("--"):
            nxt = args[i + 1] if i + 1 < len(args) else None
            if nxt is not None and not str(nxt).startswith("-"):
                out[a] = str(nxt)
                i += 1
            else:
                out[a] = True
        i += 1
    return out


def port_of(address):
    return int(str(address).rsplit(":", 1)[1])


def is_loopback(address):
    return str(address).startswith(LOOPBACK)


class Render:
    """The rendered objects, indexed by kind and name."""

    def __init__(self, docs):
        self.docs = [d for d in docs if d]
        self.by = {(d["kind"], d["metadata"]["name"]): d for d in self.docs}

    def get(self, kind, name):
        return self.by.get((kind, name))

    def secret_data(self, name):
        s = self.get("Secret", name)
        if s is None:
            return None
        data = {k: base64.b64decode(v) for k, v in (s.get("data") or {}).items()}
        data.update({k: v.encode() for k, v in (s.get("stringData") or {}).items()})
        return data


class Checker:
    def __init__(self, render):
        self.r = render
        self.problems = []

    def fail(self, msg):
        self.problems.append(msg)

    # ---- pods ------------------------------------------------------------------------------
    def pod_of(self, kind, name):
        obj = self.r.get(kind, name)
        if obj is None:
            self.fail(f"no {kind} {name} in the render")
            return None, None
        tmpl = obj["spec"]["template"]
        return tmpl, tmpl["spec"]

    def mounted_file(self, pod, container, path, what):
        """The bytes of `path` as the container sees it (a key of a read-only secret mount)."""
        directory, key = os.path.split(path)
        mounts = [m for m in container.get("volumeMounts", []) if m["mountPath"] == directory]
        if not mounts:
            self.fail(f"{container['name']}: {what} {path}: nothing is mounted at {directory}")
            return None
        m = mounts[0]
        if not m.get("readOnly"):
            self.fail(f"{container['name']}: the mount {directory} of {what} is not readOnly")
        vols = [v for v in pod.get("volumes", []) if v["name"] == m["name"]]
        if not vols or "secret" not in vols[0]:
            self.fail(f"{container['name']}: {what} {path}: volume {m['name']} is not a Secret")
            return None
        secret = vols[0]["secret"]["secretName"]
        data = self.r.secret_data(secret)
        if data is None:
            self.fail(f"{container['name']}: {what}: Secret {secret} is not in the render")
            return None
        if key not in data:
            self.fail(f"{container['name']}: {what}: Secret {secret} has no key {key}")
            return None
        return data[key]

    def metrics_scraped(self, tmpl, container, flags):
        metrics = flags.get("--metrics")
        if not isinstance(metrics, str) or not metrics.startswith("0.0.0.0:"):
            self.fail(f"{container['name']}: --metrics={metrics} is not bound to 0.0.0.0 "
                      "(the default is loopback, which Prometheus cannot scrape)")
            return
        ann = tmpl["metadata"].get("annotations", {})
        if ann.get("prometheus.io/scrape") != "true":
            self.fail(f"{container['name']}: pod lacks prometheus.io/scrape: \"true\"")
        if str(ann.get("prometheus.io/port")) != str(port_of(metrics)):
            self.fail(f"{container['name']}: prometheus.io/port {ann.get('prometheus.io/port')} "
                      f"is not the metrics port {port_of(metrics)}")
        self.container_port(container, "metrics", port_of(metrics))

    def container_port(self, container, name, number):
        ports = {p.get("name"): p["containerPort"] for p in container.get("ports", [])}
        if ports.get(name) != number:
            self.fail(f"{container['name']}: container port {name} is {ports.get(name)}, "
                      f"the flags say {number}")

    def no_token_in_spec(self, container):
        for e in container.get("env", []):
            if e.get("name") == "LANDER_TOKEN" and "value" in e:
                self.fail(f"{container['name']}: LANDER_TOKEN is a literal in the pod spec")
        if "--token" in parse_args(container.get("args", [])):
            self.fail(f"{container['name']}: a token on the command line")

    # ---- the server ------------------------------------------------------------------------
    def probe(self, pod, container, kind, grpc_port):
        p = container.get(kind)
        if p is None:
            self.fail(f"{container['name']}: no {kind}")
            return
        if "grpc" in p:
            self.fail(f"{container['name']}: {kind} is a native grpc probe, which speaks "
                      "plaintext to a TLS port")
            return
        cmd = (p.get("exec") or {}).get("command") or []
        if not cmd or os.path.basename(cmd[0]) != "lander-client" or "health" not in cmd:
            self.fail(f"{container['name']}: {kind} is not `lander-client ... health` ({p})")
            return
        flags = parse_args(cmd[1:])
        if port_of(flags.get("--server", ":0")) != grpc_port:
            self.fail(f"{container['name']}: {kind} dials {flags.get('--server')}, "
                      f"not the gRPC port {grpc_port}")
        if "--tls-ca" not in flags:
            self.fail(f"{container['name']}: {kind} does not use TLS (--tls-ca)")
        else:
            self.mounted_file(pod, container, flags["--tls-ca"], f"{kind} --tls-ca")

    def server(self):
        tmpl, pod = self.pod_of("Deployment", SERVER)
        if pod is None:
            return None
        if not (pod.get("securityContext") or {}).get("runAsNonRoot"):
            self.fail("server pod: runAsNonRoot is not set")
        for c in pod["containers"]:
            flags = parse_args(c.get("args", []))
            listen = flags.get("--listen")
            if not isinstance(listen, str):
                self.fail(f"{c['name']}: no --listen")
                continue
            if "--insecure" in flags:
                self.fail(f"{c['name']}: --insecure")
            if not is_loopback(listen):
                for f in ("--tls-cert", "--tls-key", "--auth-tokens"):
                    if f not in flags:
                        self.fail(f"{c['name']}: plaintext listener {listen}: no {f}")
            for f in CREDENTIAL_FLAGS:
                if isinstance(flags.get(f), str):
                    self.mounted_file(pod, c, flags[f], f)
            self.container_port(c, "grpc", port_of(listen))
            self.probe(pod, c, "readinessProbe", port_of(listen))
            self.probe(pod, c, "livenessProbe", port_of(listen))
            self.metrics_scraped(tmpl, c, flags)
            self.no_token_in_spec(c)
        return tmpl

    def drain(self, tmpl):
        """What a rolling update or node drain needs to lose no env (issue 17)."""
        pod = tmpl["spec"]
        c = pod["containers"][0]
        grace = float(parse_args(c.get("args", [])).get("--grace-period", 5))
        pre_stop = (((c.get("lifecycle") or {}).get("preStop") or {}).get("exec") or {})
        cmd = pre_stop.get("command") or []
        sleep = float(cmd[1]) if len(cmd) == 2 and os.path.basename(cmd[0]) == "sleep" else 0.0
        budget = pod.get("terminationGracePeriodSeconds", 30)
        if budget <= grace + sleep:
            self.fail(f"terminationGracePeriodSeconds {budget} does not exceed the drain timeout "
                      f"{grace} s + preStop {sleep} s: Kubernetes would SIGKILL a drain on time")
        if (c.get("readinessProbe") or {}).get("failureThreshold", 3) != 1:
            self.fail("readinessProbe failureThreshold is not 1: a draining pod stays ready")
        rolling = (self.r.get("Deployment", SERVER)["spec"].get("strategy") or {}).get(
            "rollingUpdate") or {}
        if str(rolling.get("maxUnavailable", "25%")) not in ("0", "0%"):
            self.fail(f"rolling update maxUnavailable {rolling.get('maxUnavailable')}: a pod may "
                      "drain before its replacement is ready")
        pdbs = [d for d in self.r.docs if d["kind"] == "PodDisruptionBudget"]
        labels = tmpl["metadata"].get("labels", {})
        fits = [p for p in pdbs
                if all(labels.get(k) == v
                       for k, v in p["spec"].get("selector", {}).get("matchLabels", {}).items())
                and p["spec"].get("selector", {}).get("matchLabels")]
        if not fits:
            self.fail("no PodDisruptionBudget selects the server pods")
        elif str(fits[0]["spec"].get("maxUnavailable", "")) != "1" and \
                "minAvailable" not in fits[0]["spec"]:
            self.fail(f"PodDisruptionBudget {fits[0]['metadata']['name']} does not bound "
                      "evictions to one pod at a time")

    def service(self, server_tmpl):
        svc = self.r.get("Service", SERVER)
        if svc is None:
            self.fail(f"no Service {SERVER}")
            return {}
        spec = svc["spec"]
        if spec.get("clusterIP") != "None":
            self.fail(f"Service {SERVER} is not headless (clusterIP: None): the trainer "
                      "could not resolve the pods")
        labels = (server_tmpl or {}).get("metadata", {}).get("labels", {})
        if not spec.get("selector") or any(labels.get(k) != v for k, v in spec["selector"].items()):
            self.fail(f"Service {SERVER} selector {spec.get('selector')} misses the server pods")
        ports = {p["name"]: p for p in spec.get("ports", [])}
        for name in ("grpc", "metrics"):
            if name not in ports:
                self.fail(f"Service {SERVER} has no port {name}")
            elif ports[name].get("targetPort") not in (name, ports[name]["port"]):
                self.fail(f"Service {SERVER} port {name} targets {ports[name].get('targetPort')}")
        return ports

    # ---- the trainer -----------------------------------------------------------------------
    def trainer(self, service_ports):
        tmpl, pod = self.pod_of("Job", TRAINER)
        if pod is None:
            return None
        if pod.get("restartPolicy") not in ("Never", "OnFailure"):
            self.fail(f"trainer pod restartPolicy {pod.get('restartPolicy')}")
        c = pod["containers"][0]
        args = c.get("args", [])
        flags = parse_args(args)
        if not args or args[0] != "train":
            self.fail(f"trainer args do not start with `train`: {args[:1]}")
        want = f"dns:///{SERVER}:{service_ports.get('grpc', {}).get('port')}"
        if flags.get("--server") != want:
            self.fail(f"trainer dials {flags.get('--server')}, not the headless Service {want}")
        for f in ("--tls-ca", "--token-file"):
            if not isinstance(flags.get(f), str):
                self.fail(f"trainer: no {f}")
        files = {f: self.mounted_file(pod, c, flags[f], f)
                 for f in CREDENTIAL_FLAGS if isinstance(flags.get(f), str)}
        self.metrics_scraped(tmpl, c, flags)
        self.no_token_in_spec(c)
        return files

    # ---- what the Secrets hold -------------------------------------------------------------
    def credentials_fit(self, trainer_files):
        tls = self.r.secret_data(self.secret_of("Deployment", SERVER, "/etc/lander/tls")) or {}
        tokens = self.r.secret_data(self.secret_of("Deployment", SERVER, "/etc/lander/tokens")) or {}
        ca, token = trainer_files.get("--tls-ca"), trainer_files.get("--token-file")
        if ca is None or token is None or "server.pem" not in tls:
            self.fail("cannot compare the trainer's credentials with the server's")
            return
        with tempfile.TemporaryDirectory() as d:
            for name, data in (("ca.pem", ca), ("server.pem", tls["server.pem"])):
                with open(os.path.join(d, name), "wb") as f:
                    f.write(data)
            v = subprocess.run(["openssl", "verify", "-CAfile", f"{d}/ca.pem", "-verify_hostname",
                                SERVER, f"{d}/server.pem"], capture_output=True, text=True)
            if v.returncode != 0:
                self.fail(f"the trainer's CA does not verify the server certificate for {SERVER}: "
                          f"{v.stdout.strip()} {v.stderr.strip()}")
        digest = hashlib.sha256(token.strip()).hexdigest()
        lines = [ln.split() for ln in tokens.get("auth-tokens", b"").decode().splitlines()
                 if ln.strip() and not ln.lstrip().startswith("#")]
        if not any(ln[:2] == [digest, TRAINER] for ln in lines):
            self.fail(f"the server's auth-tokens has no line `<sha256 of the trainer's token> "
                      f"{TRAINER}`")
        if any(token.strip().decode() in ln for ln in map(" ".join, lines)):
            self.fail("the server's auth-tokens holds the token itself, not its digest")

    def secret_of(self, kind, name, mount_path):
        pod = self.r.get(kind, name)["spec"]["template"]["spec"]
        for c in pod["containers"]:
            for m in c.get("volumeMounts", []):
                if m["mountPath"] == mount_path:
                    for v in pod["volumes"]:
                        if v["name"] == m["name"] and "secret" in v:
                            return v["secret"]["secretName"]
        return None

    def run(self):
        tmpl = self.server()
        if tmpl is not None:
            self.drain(tmpl)
        ports = self.service(tmpl)
        files = self.trainer(ports)
        if files is not None and not self.problems:
            self.credentials_fit(files)
        return self.problems


def check(docs):
    try:
        return Checker(Render(copy.deepcopy(docs))).run()
    except (KeyError, IndexError, TypeError, ValueError) as e:
        return [f"malformed render: {type(e).__name__} {e}"]


# ---- broken renders the checker must reject ---------------------------------------------------
def find(docs, kind, name):
    return next(d for d in docs if d and d["kind"] == kind and d["metadata"]["name"] == name)


def server_c(docs):
    return find(docs, "Deployment", SERVER)["spec"]["template"]["spec"]["containers"][0]


def trainer_c(docs):
    return find(docs, "Job", TRAINER)["spec"]["template"]["spec"]["containers"][0]


def drop_arg(c, flag):
    c["args"] = [a for a in c["args"] if not str(a).startswith(flag)]


def set_arg(c, flag, value):
    drop_arg(c, flag)
    c["args"].append(f"{flag}={value}")


def replace_in_auth_tokens(docs):
    for d in docs:
        if d and d["kind"] == "Secret" and "auth-tokens" in (d.get("data") or {}):
            d["data"]["auth-tokens"] = base64.b64encode(b"0" * 64 + b" lander-trainer\n").decode()


def swap_server_cert_for_ca(docs):
    for d in docs:
        if d and d["kind"] == "Secret" and "server.pem" in (d.get("data") or {}):
            d["data"]["server.pem"] = d["data"]["ca.pem"]


MUTATIONS = {
    "server without --auth-tokens": lambda d: drop_arg(server_c(d), "--auth-tokens"),
    "server without --tls-cert": lambda d: drop_arg(server_c(d), "--tls-cert"),
    "server with --insecure": lambda d: server_c(d)["args"].append("--insecure"),
    "server key not in its Secret": lambda d: set_arg(server_c(d), "--tls-key",
                                                      "/etc/lander/tls/other.key"),
    "server cert from an unmounted path": lambda d: set_arg(server_c(d), "--tls-cert",
                                                            "/tmp/server.pem"),
    "native grpc readiness probe": lambda d: server_c(d).update(
        readinessProbe={"grpc": {"port": 50051}}),
    "no liveness probe": lambda d: server_c(d).pop("livenessProbe"),
    "probe without TLS": lambda d: server_c(d)["livenessProbe"]["exec"].update(
        command=["lander-client", "--server=127.0.0.1:50051", "health"]),
    "tls volume from a missing Secret": lambda d: find(d, "Deployment", SERVER)["spec"][
        "template"]["spec"]["volumes"][0]["secret"].update(secretName="nonexistent"),
    "server metrics on loopback": lambda d: set_arg(server_c(d), "--metrics", "127.0.0.1:9464"),
    "Service not headless": lambda d: find(d, "Service", SERVER)["spec"].pop("clusterIP"),
    "trainer without --token-file": lambda d: drop_arg(trainer_c(d), "--token-file"),
    "trainer token literal in env": lambda d: trainer_c(d).setdefault("env", []).append(
        {"name": "LANDER_TOKEN", "value": "secret"}),
    "trainer dials another name": lambda d: set_arg(trainer_c(d), "--server",
                                                    "dns:///elsewhere:50051"),
    "trainer's token not in auth-tokens": replace_in_auth_tokens,
    "server certificate not for lander-server": swap_server_cert_for_ca,
    "pod grace period shorter than the drain": lambda d: find(d, "Deployment", SERVER)["spec"][
        "template"]["spec"].update(terminationGracePeriodSeconds=20),
    "preStop sleep eats the grace period": lambda d: server_c(d).update(
        lifecycle={"preStop": {"exec": {"command": ["sleep", "20"]}}}),
    "readiness slow to see a drain": lambda d: server_c(d)["readinessProbe"].update(
        failureThreshold=3),
    "rolling update takes a pod down first": lambda d: find(d, "Deployment", SERVER)["spec"][
        "strategy"]["rollingUpdate"].update(maxUnavailable=1),
    "no PodDisruptionBudget": lambda d: d.remove(find(d, "PodDisruptionBudget", SERVER)),
    "PodDisruptionBudget selects other pods": lambda d: find(d, "PodDisruptionBudget", SERVER)[
        "spec"]["selector"].update(matchLabels={"app": "other"}),
}


# ---- driver ------------------------------------------------------------------------------------
def committed_secrets(base):
    """Files beside the manifests (pki/ aside, which is git-ignored) that hold key material."""
    bad = []
    for root, dirs, files in os.walk(base):
        dirs[:] = [d for d in dirs if not (root == base and d == "pki")]
        for f in files:
            with open(os.path.join(root, f), "rb") as fh:
                text = fh.read()
            if b"PRIVATE KEY" in text or b"BEGIN CERTIFICATE" in text:
                bad.append(os.path.join(root, f))
    return bad


def main():
    src = os.path.abspath(sys.argv[1])
    base = os.path.join(src, "docker", "k8s")
    kubectl = os.environ.get("LANDER_KUBECTL") or shutil.which("kubectl")
    if not kubectl:
        sys.exit("FAIL: kubectl not found (Debian kubernetes-client; scripts/install-deps.sh)")
    failures = []

    bad = committed_secrets(base)
    if bad:
        failures.append(f"key material committed beside the manifests: {bad}")
    with open(os.path.join(base, ".gitignore")) as f:
        if "/pki/" not in f.read().split():
            failures.append("docker/k8s/.gitignore does not ignore /pki/")

    with tempfile.TemporaryDirectory() as tmp:
        work = os.path.join(tmp, "k8s")
        shutil.copytree(base, work, ignore=shutil.ignore_patterns("pki"))
        subprocess.run([os.path.join(src, "docker", "pki", "stack-pki.sh"),
                        os.path.join(work, "pki"), SERVER], check=True)
        out = subprocess.run([kubectl, "kustomize", work], capture_output=True, text=True)
        if out.returncode != 0:
            sys.exit(f"FAIL: kubectl kustomize: {out.stderr}")
        docs = list(yaml.safe_load_all(out.stdout))
        print(f"rendered {len(docs)} objects with {kubectl}: "
              + ", ".join(f"{d['kind']}/{d['metadata']['name']}" for d in docs if d))
        generated = os.listdir(os.path.join(work, "pki"))

    problems = check(docs)
    failures += [f"render: {p}" for p in problems]
    if not problems:
        print("ok: the render meets every invariant")
    for name, mutate in MUTATIONS.items():
        broken = copy.deepcopy(docs)
        mutate(broken)
        found = check(broken)
        if not found:
            failures.append(f"the checker accepted a broken render: {name}")
        else:
            print(f"ok: rejected {name}: {found[0]}")
    print(f"stack-pki.sh made {sorted(generated)}")

    for f in failures:
        print(f"FAIL: {f}")
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
