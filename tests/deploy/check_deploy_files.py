#!/usr/bin/env python3
"""Checks the container and Kubernetes deployment files for facts that would break a deploy.

    python3 tests/deploy/check_deploy_files.py [NAVRL_BINARY]

Reads docker/compose.yaml, docker/Dockerfile and every manifest in deploy/k8s/, and checks
what no YAML schema catches: one image everywhere, a scalable actor with one core, the
discovery port agreeing between the server, its Service and every client, volumes and config
files that exist where they are mounted, and the wrapper scripts (the actor id, the learner's
resume/idle logic), which it runs against stand-ins for `ip` and `navrl`. Given a navrl
binary it also runs `navrl config` on exactly the options and config file each process would
start with. `docker-compose config -q` runs when docker-compose is on PATH.

Needs python3 and PyYAML (Debian: python3-yaml). Exits 0 when every check passes, 1 when one
fails (each failure names the file and the fact), 2 on a usage error.
"""

import json
import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

try:
    import yaml
except ImportError:
    sys.exit("check_deploy_files: needs PyYAML (Debian: apt-get install python3-yaml)")

ROOT = Path(__file__).resolve().parents[2]
COMPOSE = ROOT / "docker" / "compose.yaml"
DOCKERFILE = ROOT / "docker" / "Dockerfile"
K8S = ROOT / "deploy" / "k8s"
INSTALL_DEPS = ROOT / "deploy" / "install-deps.sh"

DISCOVERY_PROGRAM = "fast-discovery-server"
ACTOR_ID_MAX = 1 << 20  # actors/actor.cpp: --id range; read from `navrl actor --help` if given
TIMEOUT_S = 60


class Report:
    def __init__(self):
        self.passed = self.failed = self.skipped = 0

    def check(self, ok, where, fact, detail=""):
        where = os.path.relpath(where, ROOT) if isinstance(where, Path) else where
        if ok:
            self.passed += 1
            print(f"ok   {where}: {fact}")
        else:
            self.failed += 1
            print(f"FAIL {where}: {fact}" + (f" -- {detail}" if detail else ""))
        return ok

    def skip(self, where, fact, why):
        where = os.path.relpath(where, ROOT) if isinstance(where, Path) else where
        self.skipped += 1
        print(f"skip {where}: {fact} -- {why}")


R = Report()


# ---------------------------------------------------------------- helpers

def interpolate(value):
    """Compose variable interpolation with the defaults (no .env): $$, ${V:-d}, ${V-d}, ${V}."""
    if isinstance(value, list):
        return [interpolate(v) for v in value]
    if isinstance(value, dict):
        return {k: interpolate(v) for k, v in value.items()}
    if not isinstance(value, str):
        return value

    def sub(m):
        if m.group(0) == "$$":
            return "$"
        body = m.group(1) or m.group(2)
        # The file's defaults, not this shell's environment: checks do not depend on it.
        return re.split(r":?-", body, maxsplit=1)[1] if "-" in body else ""

    return re.sub(r"\$\$|\$\{([^}]*)\}|\$([A-Za-z_][A-Za-z0-9_]*)", sub, value)


def argv_of(value):
    """A compose/k8s command (list or string) as an argv list."""
    if value is None:
        return []
    if isinstance(value, str):
        return shlex.split(value)
    return [str(v) for v in value]


def compose_argv(svc, image_entrypoint):
    """The argv a container of an (already interpolated) compose service starts."""
    entry = svc.get("entrypoint")
    entry = argv_of(entry) if entry is not None else image_entrypoint
    return entry + argv_of(svc.get("command"))


def option(argv, name):
    """Value of `--name VALUE` / `--name=VALUE` (last one wins), else None."""
    found = None
    for i, a in enumerate(argv):
        if a == name and i + 1 < len(argv):
            found = argv[i + 1]
        elif a.startswith(name + "="):
            found = a[len(name) + 1:]
    return found


def sets(argv):
    out = {}
    for i, a in enumerate(argv):
        if a == "--set" and i + 1 < len(argv) and "=" in argv[i + 1]:
            k, v = argv[i + 1].split("=", 1)
            out[k] = v
    return out


def cpu_cores(q):
    """Kubernetes/compose CPU quantity -> cores (float), None if unparsable."""
    if q is None:
        return None
    s = str(q).strip()
    try:
        return float(s[:-1]) / 1000 if s.endswith("m") else float(s)
    except ValueError:
        return None


def mem_bytes(q):
    s = str(q).strip()
    units = {"Ki": 2**10, "Mi": 2**20, "Gi": 2**30, "Ti": 2**40, "k": 1e3, "K": 1e3, "M": 1e6,
             "G": 1e9, "T": 1e12}
    for u in sorted(units, key=len, reverse=True):
        if s.endswith(u):
            return float(s[: -len(u)]) * units[u]
    return float(s)


def split_host_port(s):
    if not s or ":" not in s:
        return None, None
    host, port = s.rsplit(":", 1)
    return host, int(port) if port.isdigit() else None


def discovery_port_in(argv):
    p = option(argv, "-p")
    return int(p) if p and p.isdigit() else None


def stub_dir():
    """A PATH directory with stand-ins: `ip` prints $STUB_ADDR as `ip -4 -o addr` would;
    `navrl` writes its arguments to $STUB_ARGS, then exits $STUB_RC or, with STUB_WAIT=1,
    runs until SIGTERM (recording it in $STUB_ARGS.term)."""
    d = Path(tempfile.mkdtemp(prefix="navrl-deploy-check-"))
    (d / "ip").write_text(
        '#!/bin/sh\n[ -n "${STUB_ADDR:-}" ] && '
        'echo "2: eth0    inet $STUB_ADDR brd 0.0.0.0 scope global eth0\\       valid_lft forever"\n'
        "exit 0\n")
    (d / "navrl").write_text(
        '#!/bin/sh\nprintf "%s\\n" "$@" > "$STUB_ARGS"\n'
        'if [ "${STUB_WAIT:-0}" = 1 ]; then\n'
        '  trap \'echo TERM > "$STUB_ARGS.term"; exit 0\' TERM\n'
        "  while :; do sleep 0.05; done\nfi\n"
        'exit "${STUB_RC:-0}"\n')
    for f in ("ip", "navrl"):
        (d / f).chmod(0o755)
    return d


def run_stubbed(argv, env_extra, stubs, timeout=10):
    """Runs argv with the stand-ins first on PATH; returns (rc, output, navrl argv or None)."""
    args_file = stubs / f"args-{time.monotonic_ns()}"
    env = {"PATH": f"{stubs}:/usr/bin:/bin", "STUB_ARGS": str(args_file), "HOME": str(stubs)}
    env.update(env_extra)
    try:
        p = subprocess.run(argv, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, "timed out", None
    called = args_file.read_text().splitlines() if args_file.exists() else None
    return p.returncode, p.stdout + p.stderr, called


def navrl_config(binary, argv, env_extra):
    """Runs `navrl config` with a process' options; returns (ok, effective config or message)."""
    env = dict(os.environ)
    env.pop("NAVRL_DISCOVERY", None)
    env.update(env_extra)
    try:
        p = subprocess.run([binary, "config", *argv], env=env, capture_output=True, text=True,
                           timeout=TIMEOUT_S, cwd=tempfile.gettempdir())
    except subprocess.TimeoutExpired:
        return False, f"navrl config timed out after {TIMEOUT_S} s"
    if p.returncode != 0:
        return False, (p.stderr or p.stdout).strip()
    try:
        return True, yaml.safe_load(p.stdout)
    except yaml.YAMLError as e:
        return False, f"navrl config printed no YAML: {e}"


def config_options(navrl_args, subcommand, config_file=None):
    """A captured `navrl actor|learner ...` argv as options `navrl config` accepts."""
    if not navrl_args or navrl_args[0] != subcommand:
        return None
    out, skip = [], False
    drop_with_value = {"--id", "--cpu", "--max-seconds", "--level"}
    for a in navrl_args[1:]:
        if skip:
            skip = False
        elif a in drop_with_value:
            skip = True
        elif a != "--resume":
            out.append(a)
    if config_file:
        out = [config_file if (i > 0 and out[i - 1] == "--config") else a
               for i, a in enumerate(out)]
    return out


def sh_syntax(script):
    p = subprocess.run(["sh", "-n"], input=script, capture_output=True, text=True, timeout=10)
    return p.returncode == 0, p.stderr.strip()


# ---------------------------------------------------------------- Dockerfile

def check_dockerfile():
    text = DOCKERFILE.read_text()
    lines = [ln.strip() for ln in text.splitlines() if ln.strip() and not ln.strip().startswith("#")]
    froms = [ln for ln in lines if ln.upper().startswith("FROM ")]
    stages = [m.group(1) for ln in froms if (m := re.search(r"\sAS\s+(\S+)", ln, re.I))]
    R.check(len(froms) >= 2 and len(stages) == len(froms), DOCKERFILE,
            "multi-stage: at least two FROM lines, each named with AS", f"FROM lines: {froms}")
    for ln in lines:
        if m := re.search(r"--from=(\S+)", ln):
            R.check(m.group(1) in stages, DOCKERFILE, f"COPY --from={m.group(1)} names a stage",
                    f"stages: {stages}")
    users = [ln.split(None, 1)[1] for ln in lines if ln.upper().startswith("USER ")]
    final_user = users[-1].split(":")[0] if users else None
    R.check(final_user not in (None, "root", "0"), DOCKERFILE, "runs as a non-root USER",
            f"last USER: {final_user}")
    copies = [ln.split()[1:-1] for ln in lines if ln.upper().startswith("COPY ") and "install-deps" in ln]
    srcs = [s for c in copies for s in c if not s.startswith("--")]
    R.check(bool(srcs) and all((ROOT / s).is_file() for s in srcs), DOCKERFILE,
            "the install-deps script it copies exists", f"COPY sources: {srcs}")
    entry = [ln for ln in lines if ln.upper().startswith("ENTRYPOINT")]
    try:
        ep = json.loads(entry[-1].split(None, 1)[1]) if entry else []
    except ValueError:
        ep = shlex.split(entry[-1].split(None, 1)[1])
    return ep


def check_install_deps():
    text = INSTALL_DEPS.read_text()
    R.check(re.search(r"\bfastdds-tools\b", text) is not None, INSTALL_DEPS,
            f"installs fastdds-tools ({DISCOVERY_PROGRAM} for the discovery service)")
    R.check(re.search(r"\biproute2\b", text) is not None, INSTALL_DEPS,
            "installs iproute2 (`ip`, which the compose actor reads its address with)")


# ---------------------------------------------------------------- compose

def check_compose(image_entrypoint, binary, stubs):
    doc = yaml.safe_load(COMPOSE.read_text())
    services = doc.get("services") or {}
    for name in ("discovery", "learner", "actor"):
        R.check(name in services, COMPOSE, f"has a service '{name}'")
    if not all(n in services for n in ("discovery", "learner", "actor")):
        return {}
    svc = {n: interpolate(s) for n, s in services.items()}

    images = {n: s.get("image") for n, s in svc.items()}
    R.check(len(set(images.values())) == 1 and None not in images.values(), COMPOSE,
            "every service uses the same image", f"images: {images}")
    for n, s in svc.items():
        b = s.get("build")
        if b is None:
            continue
        ctx = (COMPOSE.parent / (b if isinstance(b, str) else b.get("context", "."))).resolve()
        df = ctx / (b.get("dockerfile", "Dockerfile") if isinstance(b, dict) else "Dockerfile")
        R.check(ctx == ROOT and df.resolve() == DOCKERFILE, COMPOSE,
                f"service '{n}' builds docker/Dockerfile with the repository as context",
                f"context {ctx}, dockerfile {df}")

    actor = svc["actor"]
    fixed = [k for k in ("container_name", "ports", "hostname", "mac_address") if k in actor]
    actor_nets = actor.get("networks")
    if isinstance(actor_nets, dict):
        fixed += [f"networks.{n}.ipv4_address" for n, v in actor_nets.items()
                  if isinstance(v, dict) and "ipv4_address" in v]
    R.check(not fixed, COMPOSE, "service 'actor' scales (no container_name, ports, hostname "
            "or fixed address)", f"has {fixed}")
    for n, s in svc.items():
        a = cpu_cores(s.get("cpus"))
        b = cpu_cores(((s.get("deploy") or {}).get("resources") or {}).get("limits", {}).get("cpus"))
        if a is not None and b is not None:
            R.check(a == b, COMPOSE, f"service '{n}': cpus equals deploy.resources.limits.cpus "
                    "(Compose rejects distinct values)", f"{a} vs {b}")
    a = cpu_cores(actor.get("cpus"))
    b = cpu_cores(((actor.get("deploy") or {}).get("resources") or {}).get("limits", {}).get("cpus"))
    R.check((a is not None or b is not None) and all(v in (None, 1.0) for v in (a, b)), COMPOSE,
            "service 'actor' is limited to one core", f"cpus {a}, deploy limit {b}")

    nets = doc.get("networks") or {}
    for n, s in svc.items():
        used = s.get("networks") or []
        used = list(used) if isinstance(used, (list, dict)) else []
        R.check(bool(used) and all(u in nets for u in used) and "network_mode" not in s, COMPOSE,
                f"service '{n}' is on a declared user-defined network", f"networks {used}")
    R.check(bool(nets) and all((v or {}).get("driver", "bridge") == "bridge" for v in nets.values()),
            COMPOSE, "its networks are bridge networks", f"{nets}")

    declared_vols = set((doc.get("volumes") or {}).keys())
    mounts = {}
    for n, s in svc.items():
        for v in s.get("volumes") or []:
            src, target = (v.split(":")[0], v.split(":")[1]) if isinstance(v, str) else (
                v.get("source"), v.get("target"))
            mounts.setdefault(n, []).append(target)
            if src and not src.startswith((".", "/", "~")):
                R.check(src in declared_vols, COMPOSE,
                        f"service '{n}' mounts a declared volume '{src}'", f"declared: {declared_vols}")

    # The discovery server: the image's ENTRYPOINT is navrl, so the service must override it.
    disc = compose_argv(svc["discovery"], image_entrypoint)
    R.check(bool(disc) and Path(disc[0]).name == DISCOVERY_PROGRAM, COMPOSE,
            f"service 'discovery' runs {DISCOVERY_PROGRAM} (overriding the image's ENTRYPOINT "
            f"{image_entrypoint})", f"argv {disc[:3]}")
    R.check(option(disc, "-i") == "0", COMPOSE, "the discovery server has id 0 (-i 0), the one "
            "navrl's clients expect", f"argv {disc}")
    R.check("-b" in disc or "--backup" in disc, COMPOSE, "the discovery server keeps a backup "
            "(-b), so a restarted server knows the running processes", f"argv {disc}")
    port = discovery_port_in(disc)
    R.check(port is not None, COMPOSE, "the discovery command names its port (-p)")

    learner = compose_argv(svc["learner"], image_entrypoint)
    endpoints = [("learner --discovery", option(learner, "--discovery"))]
    for n, s in svc.items():
        env = s.get("environment") or {}
        env = dict(e.split("=", 1) for e in env) if isinstance(env, list) else env
        if "NAVRL_DISCOVERY" in env:
            endpoints.append((f"{n} NAVRL_DISCOVERY", env["NAVRL_DISCOVERY"]))
    for what, value in endpoints:
        if value is None:
            continue
        host, p = split_host_port(value)
        R.check(host == "discovery" and p == port, COMPOSE,
                f"{what} points at the discovery service's port", f"{value} vs discovery:{port}")

    # The actor's wrapper: run it with stand-ins and look at the navrl command it execs.
    actor_argv = compose_argv(actor, image_entrypoint)
    if actor_argv[:2] == ["/bin/sh", "-c"] or (actor_argv and Path(actor_argv[0]).name == "sh"):
        ok, err = sh_syntax(actor_argv[-1])
        R.check(ok, COMPOSE, "service 'actor': its shell wrapper parses (sh -n)", err)
    actor_env = {"NAVRL_DISCOVERY": (actor.get("environment") or {}).get("NAVRL_DISCOVERY", "")}
    id_max = ACTOR_ID_MAX
    results = {}
    for addr, expect in (("172.18.3.7/16", 2 * 65536 + 3 * 256 + 7),
                         ("10.95.255.254/12", 15 * 65536 + 255 * 256 + 254)):
        rc, out, called = run_stubbed(actor_argv, {**actor_env, "STUB_ADDR": addr}, stubs)
        got = option(called or [], "--id")
        results[addr] = called
        R.check(rc == 0 and got is not None and int(got) == expect and 0 <= int(got) <= id_max,
                COMPOSE, f"service 'actor' on {addr} starts navrl actor --id {expect} "
                f"(low 20 bits of the address, within 0..{id_max})",
                f"rc {rc}, navrl args {called}, output {out.strip()[:300]}")
    rc, out, called = run_stubbed(actor_argv, {**actor_env, "STUB_ADDR": "10.1.2.3/8"}, stubs)
    R.check(rc not in (0, None) and called is None, COMPOSE,
            "service 'actor' refuses a network wider than /12 (ids could collide)",
            f"rc {rc}, navrl args {called}")
    actor_navrl = results.get("172.18.3.7/16")

    # What each process runs with.
    learner_navrl = learner[1:] if learner and Path(learner[0]).name == "navrl" else learner
    runs = {"learner": (learner_navrl, "learner"), "actor": (actor_navrl, "actor")}
    effective = {}
    for n, (navrl_args, sub) in runs.items():
        opts = config_options(navrl_args, sub)
        R.check(opts is not None, COMPOSE, f"service '{n}' runs navrl {sub}", f"args {navrl_args}")
        if opts is None:
            continue
        R.check(option(opts, "--dds-profile") == "multihost", COMPOSE,
                f"service '{n}' uses --dds-profile multihost", f"options {opts}")
        if binary:
            env = ((svc[n].get("environment")) or {})
            ok, eff = navrl_config(binary, opts, {k: str(v) for k, v in env.items()})
            R.check(ok, COMPOSE, f"service '{n}': navrl config accepts its options", eff if not ok else "")
            if ok:
                effective[n] = eff
        else:
            effective[n] = {"run": {"run_id": sets(opts).get("run.run_id"),
                                    "run_dir": sets(opts).get("run.run_dir"),
                                    "preset": option(opts, "--preset")}}
    if len(effective) == 2:
        for key in ("run_id", "preset"):
            a, b = effective["learner"]["run"].get(key), effective["actor"]["run"].get(key)
            R.check(a == b, COMPOSE, f"learner and actor agree on run.{key}", f"{a} vs {b}")
        run_dir = effective["learner"]["run"].get("run_dir") or ""
        R.check(any(run_dir.startswith(t.rstrip("/") + "/") for t in mounts.get("learner", [])),
                COMPOSE, "the learner's run.run_dir is on its volume",
                f"run_dir {run_dir}, mounts {mounts.get('learner')}")
    return doc


def check_docker_compose_cli():
    exe = shutil.which("docker-compose")
    if not exe:
        R.skip(COMPOSE, "docker-compose config -q", "no docker-compose on PATH")
        return
    try:
        p = subprocess.run([exe, "-f", str(COMPOSE), "config", "-q"], capture_output=True,
                           text=True, timeout=TIMEOUT_S)
        R.check(p.returncode == 0, COMPOSE, "docker-compose config -q accepts it",
                (p.stderr or p.stdout).strip())
    except subprocess.TimeoutExpired:
        R.check(False, COMPOSE, "docker-compose config -q accepts it", "timed out")


# ---------------------------------------------------------------- Kubernetes

def pod_spec(doc):
    if doc.get("kind") in ("Deployment", "StatefulSet", "DaemonSet", "Job"):
        return ((doc.get("spec") or {}).get("template") or {}).get("spec") or {}
    if doc.get("kind") == "Pod":
        return doc.get("spec") or {}
    return None


def containers(spec):
    return (spec.get("initContainers") or []) + (spec.get("containers") or [])


def env_of(c):
    return {e["name"]: e.get("value") for e in c.get("env") or [] if "name" in e}


def check_k8s(compose_image, binary, stubs):
    files = sorted(K8S.glob("*.yaml"))
    manifests = [f for f in files if f.name != "kustomization.yaml"]
    docs = []  # (file, doc)
    for f in manifests:
        try:
            loaded = [d for d in yaml.safe_load_all(f.read_text()) if d]
            R.check(all(isinstance(d, dict) and d.get("apiVersion") and d.get("kind")
                        and (d.get("metadata") or {}).get("name") for d in loaded), f,
                    "parses; every object has apiVersion, kind and metadata.name")
            docs += [(f, d) for d in loaded]
        except yaml.YAMLError as e:
            R.check(False, f, "parses as YAML", str(e))
    by = lambda kind: [(f, d) for f, d in docs if d.get("kind") == kind]
    name_of = lambda d: d["metadata"]["name"]

    kust = K8S / "kustomization.yaml"
    if kust.exists():
        listed = (yaml.safe_load(kust.read_text()) or {}).get("resources") or []
        R.check(sorted(listed) == sorted(f.name for f in manifests), kust,
                "lists exactly the manifests in deploy/k8s", f"{listed}")

    namespaces = [name_of(d) for _, d in by("Namespace")]
    ns_used = {(d.get("metadata") or {}).get("namespace") for _, d in docs if d["kind"] != "Namespace"}
    R.check(len(ns_used) == 1 and (not namespaces or ns_used == set(namespaces)), K8S,
            "every object is in the one namespace", f"namespaces used {ns_used}, declared {namespaces}")
    ns = next(iter(ns_used)) if len(ns_used) == 1 else None

    workloads = [(f, d) for f, d in docs if pod_spec(d) is not None]
    configmaps = {name_of(d): d for _, d in by("ConfigMap")}
    services = {name_of(d): (f, d) for f, d in by("Service")}

    for f, d in workloads:
        w = f"{d['kind']} {name_of(d)}"
        spec = pod_spec(d)
        labels = ((d["spec"].get("template") or {}).get("metadata") or {}).get("labels") or {}
        match = (d["spec"].get("selector") or {}).get("matchLabels") or {}
        R.check(bool(match) and all(labels.get(k) == v for k, v in match.items()), f,
                f"{w}: selector matches its pod labels", f"{match} vs {labels}")
        for c in containers(spec):
            R.check(c.get("image") == compose_image, f, f"{w}/{c.get('name')}: image is "
                    f"{compose_image}, the one compose builds", f"image {c.get('image')}")
        vols = {v["name"]: v for v in spec.get("volumes") or []}
        claims = {(t.get("metadata") or {}).get("name")
                  for t in d["spec"].get("volumeClaimTemplates") or []}
        for c in containers(spec):
            for m in c.get("volumeMounts") or []:
                R.check(m.get("name") in vols or m.get("name") in claims, f,
                        f"{w}/{c.get('name')}: volume mount '{m.get('name')}' names a declared "
                        "volume or claim template", f"volumes {sorted(vols)}, claims {sorted(claims)}")
        for v in vols.values():
            if "configMap" in v:
                R.check(v["configMap"].get("name") in configmaps, f,
                        f"{w}: volume '{v['name']}' names a ConfigMap in deploy/k8s",
                        f"ConfigMaps {sorted(configmaps)}")
        # Files under a ConfigMap mount that a command names must be keys of that ConfigMap.
        for c in containers(spec):
            argv = argv_of(c.get("command")) + argv_of(c.get("args"))
            for m in c.get("volumeMounts") or []:
                v = vols.get(m.get("name")) or {}
                if "configMap" not in v or v["configMap"].get("name") not in configmaps:
                    continue
                data = configmaps[v["configMap"]["name"]].get("data") or {}
                prefix = m["mountPath"].rstrip("/") + "/"
                for a in argv:
                    if a.startswith(prefix):
                        R.check(a[len(prefix):] in data, f, f"{w}/{c.get('name')}: {a} is a key "
                                f"of ConfigMap {v['configMap']['name']}", f"keys {sorted(data)}")

    def workload(kind, name):
        for f, d in workloads:
            if d["kind"] == kind and name_of(d) == name:
                return f, d
        R.check(False, K8S, f"has a {kind} {name}")
        return None, None

    # Discovery: the command's port, the Service, and every client's NAVRL_DISCOVERY.
    fd, dd = workload("Deployment", "navrl-discovery")
    svc_f, svc = services.get("navrl-discovery", (None, None))
    R.check(svc is not None, K8S, "has a Service navrl-discovery")
    disc_port = None
    if dd:
        c = containers(pod_spec(dd))[0]
        argv = argv_of(c.get("command")) + argv_of(c.get("args"))
        R.check(dd["spec"].get("replicas", 1) == 1, fd, "one discovery server (replicas: 1)")
        R.check(bool(argv) and Path(argv[0]).name == DISCOVERY_PROGRAM, fd,
                f"the discovery pod runs {DISCOVERY_PROGRAM} (command overrides the image's "
                "navrl ENTRYPOINT)", f"argv {argv[:3]}")
        R.check(option(argv, "-i") == "0", fd, "the discovery server has id 0 (-i 0)")
        mounts = [m.get("mountPath") for m in c.get("volumeMounts") or []]
        R.check(("-b" in argv or "--backup" in argv) and c.get("workingDir") in mounts, fd,
                "the discovery server keeps a backup (-b) in a volume (its workingDir), which "
                "outlives a container restart", f"argv {argv}, workingDir {c.get('workingDir')}, "
                f"mounts {mounts}")
        disc_port = discovery_port_in(argv)
        cports = [p.get("containerPort") for p in c.get("ports") or []]
        R.check(disc_port is not None and (not cports or disc_port in cports), fd,
                "the containerPort is the server's -p port", f"-p {disc_port}, ports {cports}")
    if svc and dd:
        ports = svc["spec"].get("ports") or []
        ok = any(p.get("port") == disc_port and p.get("targetPort", p.get("port")) in
                 (disc_port, "discovery") and p.get("protocol") == "UDP" for p in ports)
        R.check(ok, svc_f, f"Service navrl-discovery forwards UDP {disc_port}, the server's -p "
                "port", f"ports {ports}")
        sel = svc["spec"].get("selector") or {}
        labels = dd["spec"]["template"]["metadata"].get("labels") or {}
        R.check(bool(sel) and all(labels.get(k) == v for k, v in sel.items()), svc_f,
                "Service navrl-discovery selects the discovery pod", f"{sel} vs {labels}")
    allowed_hosts = {"navrl-discovery", f"navrl-discovery.{ns}", f"navrl-discovery.{ns}.svc",
                     f"navrl-discovery.{ns}.svc.cluster.local"}
    fl, learner = workload("StatefulSet", "navrl-learner")
    fa, actor = workload("Deployment", "navrl-actor")
    for f, d in ((fl, learner), (fa, actor)):
        if not d:
            continue
        c = containers(pod_spec(d))[0]
        host, p = split_host_port(env_of(c).get("NAVRL_DISCOVERY"))
        R.check(host in allowed_hosts and p == disc_port, f,
                f"{name_of(d)}: NAVRL_DISCOVERY is the discovery Service in namespace {ns} at "
                f"port {disc_port}", f"NAVRL_DISCOVERY={env_of(c).get('NAVRL_DISCOVERY')}")

    # Learner: a headless Service, a claim for /runs, and a run directory on it.
    if learner:
        spec = pod_spec(learner)
        c = containers(spec)[0]
        sname = learner["spec"].get("serviceName")
        s = services.get(sname, (None, None))[1]
        R.check(s is not None and (s["spec"].get("clusterIP") == "None"), fl,
                f"StatefulSet serviceName '{sname}' is a headless Service")
        claims = {(t.get("metadata") or {}).get("name") for t in
                  learner["spec"].get("volumeClaimTemplates") or []}
        run_mounts = [m["mountPath"] for m in c.get("volumeMounts") or [] if m.get("name") in claims]
        R.check("/runs" in run_mounts, fl, "the learner mounts a claim template at /runs",
                f"claim mounts {run_mounts}")
        run_dir = env_of(c).get("NAVRL_RUN_DIR") or ""
        R.check(any(run_dir.startswith(m.rstrip("/") + "/") for m in run_mounts), fl,
                "NAVRL_RUN_DIR is on the claim", f"NAVRL_RUN_DIR={run_dir}, mounts {run_mounts}")
        R.check((spec.get("securityContext") or {}).get("fsGroup") is not None, fl,
                "the pod sets fsGroup, so the image's non-root user can write the volume")

    # Actor: a Deployment whose pods get exactly one core.
    if actor:
        c = containers(pod_spec(actor))[0]
        res = c.get("resources") or {}
        req, lim = res.get("requests") or {}, res.get("limits") or {}
        same = set(req) == set(lim) and all(
            (cpu_cores(req[k]) == cpu_cores(lim[k])) if k == "cpu" else mem_bytes(req[k]) == mem_bytes(lim[k])
            for k in req)
        R.check(same and bool(req), fa, "actor resources: requests == limits (Guaranteed QoS)",
                f"requests {req}, limits {lim}")
        R.check(cpu_cores(lim.get("cpu")) == 1.0, fa, "actor CPU limit is one core",
                f"limits.cpu {lim.get('cpu')}")
        R.check(isinstance(actor["spec"].get("replicas"), int), fa,
                "actor replicas is set (kubectl scale deployment/navrl-actor)")
        fields = {e["name"]: ((e.get("valueFrom") or {}).get("fieldRef") or {}).get("fieldPath")
                  for e in c.get("env") or []}
        R.check(fields.get("POD_IP") == "status.podIP", fa,
                "POD_IP comes from the downward API (status.podIP), for the actor id")

    # The ConfigMap: the run config and the wrappers.
    cm = configmaps.get("navrl-config")
    cm_file = next((f for f, d in by("ConfigMap") if name_of(d) == "navrl-config"), K8S)
    R.check(cm is not None, K8S, "has a ConfigMap navrl-config")
    if not cm:
        return
    data = cm.get("data") or {}
    cfg_text = data.get("config.yaml")
    try:
        cfg = yaml.safe_load(cfg_text) if cfg_text is not None else None
        R.check(isinstance(cfg, dict), cm_file, "config.yaml parses as a YAML mapping")
    except yaml.YAMLError as e:
        R.check(False, cm_file, "config.yaml parses as YAML", str(e))
        cfg = None
    for key in (k for k in data if k.endswith(".sh")):
        ok, err = sh_syntax(data[key])
        R.check(ok, cm_file, f"{key} parses (sh -n)", err)

    tmp = stubs / "cm"
    tmp.mkdir()
    cfg_path = tmp / "config.yaml"
    cfg_path.write_text(cfg_text or "")
    effective = {}
    if binary and cfg is not None:
        ok, eff = navrl_config(binary, ["--config", str(cfg_path)], {})
        R.check(ok, cm_file, "config.yaml is accepted by navrl config --config", eff if not ok else "")

    # actor.sh with stand-ins: the id from POD_IP, and the command it would run.
    actor_called = None
    if "actor.sh" in data and actor:
        script = tmp / "actor.sh"
        script.write_text(data["actor.sh"].replace("/etc/navrl/", f"{tmp}/"))
        env = env_of(containers(pod_spec(actor))[0])
        for ip, expect in (("10.244.3.7", 4 * 65536 + 3 * 256 + 7),
                           ("10.255.255.254", 15 * 65536 + 255 * 256 + 254)):
            rc, out, called = run_stubbed(["sh", str(script)], {**env, "POD_IP": ip}, stubs)
            got = option(called or [], "--id")
            R.check(rc == 0 and got is not None and int(got) == expect and 0 <= int(got) <= ACTOR_ID_MAX,
                    cm_file, f"actor.sh with POD_IP {ip} starts navrl actor --id {expect}",
                    f"rc {rc}, navrl args {called}, output {out.strip()[:300]}")
            actor_called = actor_called or called
        rc, out, called = run_stubbed(["sh", str(script)], {**env, "POD_IP": "fd00::5"}, stubs)
        R.check(rc not in (0, None) and called is None, cm_file, "actor.sh refuses a non-IPv4 POD_IP",
                f"rc {rc}, navrl args {called}")

    # learner.sh with stand-ins: fresh start, resume, finish+idle, SIGTERM.
    learner_called = None
    if "learner.sh" in data and learner:
        script = tmp / "learner.sh"
        script.write_text(data["learner.sh"].replace("/etc/navrl/", f"{tmp}/"))
        env = {**env_of(containers(pod_spec(learner))[0])}
        run_dir = tmp / "runs" / "k8s"
        env["NAVRL_RUN_DIR"] = str(run_dir)
        learner_called = check_learner_wrapper(cm_file, script, env, run_dir, stubs)

    if binary:
        for what, called, sub, d in (("learner.sh", learner_called, "learner", learner),
                                     ("actor.sh", actor_called, "actor", actor)):
            if not called or not d:
                continue
            opts = config_options(called, sub, str(cfg_path))
            env = {k: v for k, v in env_of(containers(pod_spec(d))[0]).items() if v is not None}
            ok, eff = navrl_config(binary, opts, env)
            R.check(ok, cm_file, f"navrl config accepts what {what} runs: navrl {sub} "
                    f"{' '.join(opts)}", eff if not ok else "")
            if ok:
                effective[sub] = eff
        for sub, eff in effective.items():
            R.check(eff["dds"]["profile"] == "multihost", cm_file,
                    f"the {sub} runs with dds.profile multihost", f"{eff['dds']['profile']}")
        if len(effective) == 2:
            for key in ("run_id", "preset"):
                a, b = effective["learner"]["run"][key], effective["actor"]["run"][key]
                R.check(a == b, cm_file, f"learner and actors agree on run.{key}", f"{a} vs {b}")
            R.check(effective["learner"]["run"]["run_dir"] == str(tmp / "runs" / "k8s"), cm_file,
                    "the learner's run.run_dir is NAVRL_RUN_DIR",
                    f"{effective['learner']['run']['run_dir']}")
    elif cfg is not None:
        R.check(((cfg.get("dds") or {}).get("profile")) == "multihost", cm_file,
                "config.yaml sets dds.profile: multihost")
        R.skip(cm_file, "navrl config accepts config.yaml and the wrappers' options",
               "no navrl binary given (argv[1])")


def check_learner_wrapper(cm_file, script, env, run_dir, stubs):
    """learner.sh: starts fresh, resumes from a checkpoint, marks a finished run and idles, and
    passes SIGTERM on without marking the run finished."""
    def start(extra):
        args_file = stubs / f"largs-{time.monotonic_ns()}"
        e = {"PATH": f"{stubs}:/usr/bin:/bin", "STUB_ARGS": str(args_file), **env, **extra}
        # Output to a file, not a pipe: a child the script leaves behind would hold a pipe open.
        with open(str(args_file) + ".out", "w") as out:
            p = subprocess.Popen(["sh", str(script)], env=e, stdout=out, stderr=subprocess.STDOUT,
                                 start_new_session=True)
        p.out_path = str(args_file) + ".out"
        return p, args_file

    def wait_for(pred, timeout=10):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if pred():
                return True
            time.sleep(0.05)
        return False

    def stop(p):
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
        try:
            rc = p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            rc = None
        try:  # whatever the script left running (its own session)
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        return rc, Path(p.out_path).read_text()

    finished = run_dir / "FINISHED"
    # 1. Fresh run, navrl exits 0 by itself: no --resume, FINISHED written, the pod idles.
    p, args = start({"STUB_RC": "0"})
    idled = wait_for(finished.exists)
    time.sleep(0.3)
    idled = idled and p.poll() is None  # still running after writing FINISHED: idling
    called = args.read_text().splitlines() if args.exists() else None
    rc, out = stop(p)
    R.check(called is not None and called[:1] == ["learner"] and "--resume" not in called
            and idled and rc == 0, cm_file,
            "learner.sh: a fresh run starts without --resume; when navrl ends by itself it writes "
            "FINISHED and idles (and exits 0 on SIGTERM)",
            f"navrl args {called}, idled {idled}, rc {rc}, output {out.strip()[:300]}")
    # 2. FINISHED present: navrl is not started again.
    p, args = start({})
    time.sleep(0.5)
    rc, out = stop(p)
    R.check(not args.exists() and rc == 0 and "idling" in out, cm_file,
            "learner.sh: a finished run (FINISHED) is not trained again; the container idles",
            f"navrl started: {args.exists()}, rc {rc}, output {out.strip()[:300]}")
    # 3. A checkpoint and no FINISHED: --resume; a failing navrl's exit code is passed on.
    finished.unlink(missing_ok=True)
    (run_dir / "checkpoints").mkdir(parents=True, exist_ok=True)
    (run_dir / "checkpoints" / "latest.ckpt").write_text("stub")
    p, args = start({"STUB_RC": "3"})
    try:
        p.wait(timeout=10)
    except subprocess.TimeoutExpired:
        pass
    rc, _ = stop(p)
    called = args.read_text().splitlines() if args.exists() else None
    R.check(called is not None and "--resume" in called and rc == 3 and not finished.exists(),
            cm_file, "learner.sh: with a checkpoint it resumes (--resume); a failure's exit code "
            "is kept and the run is not marked finished",
            f"navrl args {called}, rc {rc}, FINISHED {finished.exists()}")
    # 4. SIGTERM while training: passed to navrl, exit 0, the run is not marked finished.
    p, args = start({"STUB_WAIT": "1"})
    started = wait_for(args.exists)
    time.sleep(0.3)
    rc, out = stop(p)
    term = Path(str(args) + ".term").exists()
    R.check(started and term and rc == 0 and not finished.exists(), cm_file,
            "learner.sh: SIGTERM reaches navrl (which checkpoints) and the run is not marked "
            "finished, so the next pod resumes",
            f"navrl got TERM {term}, rc {rc}, FINISHED {finished.exists()}, output {out.strip()[:300]}")
    return called


# ---------------------------------------------------------------- main

def main():
    global ACTOR_ID_MAX
    if len(sys.argv) > 2:
        print(__doc__)
        return 2
    binary = sys.argv[1] if len(sys.argv) == 2 else None
    if binary:
        binary = str(Path(binary).resolve())
        if not os.access(binary, os.X_OK):
            print(f"check_deploy_files: {binary} is not an executable navrl binary")
            return 2
        try:
            h = subprocess.run([binary, "actor", "--help"], capture_output=True, text=True,
                               timeout=TIMEOUT_S).stdout
            if m := re.search(r"--id\s+\S*\s*in\s*\[(\d+)\s*-\s*(\d+)\]", h):
                ACTOR_ID_MAX = int(m.group(2))
                print(f"note: navrl actor accepts --id in [{m.group(1)}, {m.group(2)}]")
        except subprocess.TimeoutExpired:
            pass
    for f in (COMPOSE, DOCKERFILE, INSTALL_DEPS, K8S):
        if not f.exists():
            R.check(False, f, "exists")
            print(f"deploy: {R.passed} passed, {R.failed} failed")
            return 1
    stubs = stub_dir()

    def guarded(where, fn, *args):
        """A check that crashes (e.g. on a file too broken to navigate) is a failure too."""
        try:
            return fn(*args)
        except Exception as e:  # noqa: BLE001 -- reported, never swallowed
            R.check(False, where, f"{fn.__name__} ran to the end", f"{type(e).__name__}: {e}")
            return None

    try:
        entrypoint = guarded(DOCKERFILE, check_dockerfile) or ["navrl"]
        guarded(INSTALL_DEPS, check_install_deps)
        compose = guarded(COMPOSE, check_compose, entrypoint, binary, stubs) or {}
        images = {s.get("image") for s in (compose.get("services") or {}).values()}
        guarded(COMPOSE, check_docker_compose_cli)
        guarded(K8S, check_k8s, next(iter(images)) if len(images) == 1 else None, binary, stubs)
    finally:
        shutil.rmtree(stubs, ignore_errors=True)
    print(f"deploy: {R.passed} passed, {R.failed} failed, {R.skipped} skipped")
    return 1 if R.failed else 0


if __name__ == "__main__":
    sys.exit(main())
