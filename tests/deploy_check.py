#!/usr/bin/python3
"""Checks deploy/kubernetes/bodhi.yaml against a JSON schema of the Kubernetes fields it uses
(Service v1, StatefulSet apps/v1), written from the Kubernetes API reference: every object's
known fields only (a misspelt or misplaced key fails), types and required fields, plus the
cross-references a schema cannot express (the selector matches the pod labels, probes name a
declared port, the Service targets a declared port, the grace period outlasts --drain-seconds).
kubeconform is not in Debian; this needs only python3-yaml and python3-jsonschema.
  deploy_check.py [deploy/kubernetes/bodhi.yaml]"""
import os
import re
import sys

import jsonschema
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "deploy/kubernetes/bodhi.yaml")


def obj(props, required=()):
    return {"type": "object", "properties": props, "required": list(required),
            "additionalProperties": False}


STR = {"type": "string"}
INT = {"type": "integer"}
LABELS = {"type": "object", "additionalProperties": STR}
PORT_REF = {"anyOf": [INT, {"type": "string", "pattern": "^[a-z0-9-]{1,15}$"}]}
META = obj({"name": {"type": "string", "pattern": "^[a-z0-9]([-a-z0-9]*[a-z0-9])?$"},
            "labels": LABELS, "annotations": LABELS, "namespace": STR})
PROBE = obj({"httpGet": obj({"path": STR, "port": PORT_REF, "scheme": {"enum": ["HTTP", "HTTPS"]}},
                            ["port"]),
             "periodSeconds": INT, "failureThreshold": INT, "initialDelaySeconds": INT,
             "timeoutSeconds": INT, "successThreshold": INT})
ENV = obj({"name": STR, "value": STR,
           "valueFrom": obj({"fieldRef": obj({"fieldPath": STR}, ["fieldPath"]),
                             "secretKeyRef": obj({"name": STR, "key": STR}, ["name", "key"])})},
          ["name"])
CONTAINER = obj({
    "name": STR, "image": STR, "command": {"type": "array", "items": STR},
    "args": {"type": "array", "items": STR}, "env": {"type": "array", "items": ENV},
    "resources": obj({"limits": LABELS | {"additionalProperties": {"type": ["string", "integer"]}},
                      "requests": {"type": "object"}}),
    "ports": {"type": "array", "items": obj({"name": {"type": "string", "maxLength": 15},
                                               "containerPort": INT, "protocol": STR},
                                              ["containerPort"])},
    "readinessProbe": PROBE, "livenessProbe": PROBE, "startupProbe": PROBE,
    "volumeMounts": {"type": "array", "items": obj({"name": STR, "mountPath": STR,
                                                     "readOnly": {"type": "boolean"}},
                                                    ["name", "mountPath"])},
}, ["name", "image"])
POD_SPEC = obj({
    "containers": {"type": "array", "items": CONTAINER, "minItems": 1},
    "terminationGracePeriodSeconds": INT,
    "volumes": {"type": "array", "items": obj({
        "name": STR, "secret": obj({"secretName": STR, "defaultMode": INT}, ["secretName"]),
        "configMap": obj({"name": STR})}, ["name"])},
}, ["containers"])
SERVICE = obj({
    "apiVersion": {"const": "v1"}, "kind": {"const": "Service"}, "metadata": META,
    "spec": obj({"clusterIP": STR, "selector": LABELS, "type": STR,
                 "ports": {"type": "array", "minItems": 1, "items": obj(
                     {"name": STR, "port": INT, "targetPort": PORT_REF, "protocol": STR},
                     ["port"])}}, ["ports"])}, ["apiVersion", "kind", "metadata", "spec"])
STATEFULSET = obj({
    "apiVersion": {"const": "apps/v1"}, "kind": {"const": "StatefulSet"}, "metadata": META,
    "spec": obj({"serviceName": STR, "replicas": {"type": "integer", "minimum": 0},
                 "podManagementPolicy": {"enum": ["OrderedReady", "Parallel"]},
                 "selector": obj({"matchLabels": LABELS}, ["matchLabels"]),
                 "template": obj({"metadata": META, "spec": POD_SPEC}, ["spec"])},
                ["selector", "template", "serviceName"])}, ["apiVersion", "kind", "metadata",
                                                            "spec"])
SCHEMAS = {"Service": SERVICE, "StatefulSet": STATEFULSET}

failures = []


def check(ok, what):
    print(("PASS " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


with open(path) as f:
    docs = [d for d in yaml.safe_load_all(f) if d is not None]
kinds = {d.get("kind"): d for d in docs}
check(set(kinds) == {"Service", "StatefulSet"}, f"{path}: a Service and a StatefulSet")
for d in docs:
    try:
        jsonschema.Draft7Validator(SCHEMAS[d.get("kind")]).validate(d)
        check(True, f"{d['kind']} {d['metadata']['name']} matches the schema")
    except (jsonschema.ValidationError, KeyError) as e:
        check(False, f"{d.get('kind')}: {getattr(e, 'message', e)} at "
                     f"{list(getattr(e, 'absolute_path', []))}")
if not failures:
    svc, sts = kinds["Service"], kinds["StatefulSet"]
    pod = sts["spec"]["template"]
    labels = pod["metadata"].get("labels", {})
    check(sts["spec"]["selector"]["matchLabels"].items() <= labels.items(),
          "the StatefulSet's selector matches its pod labels")
    check(svc["spec"].get("selector", {}).items() <= labels.items(),
          "the Service selects the pods")
    check(sts["spec"]["serviceName"] == svc["metadata"]["name"],
          "the StatefulSet names the headless Service")
    c = pod["spec"]["containers"][0]
    names = {p.get("name") for p in c.get("ports", [])}
    numbers = {p["containerPort"] for p in c.get("ports", [])}
    for probe in ("readinessProbe", "livenessProbe"):
        port = c.get(probe, {}).get("httpGet", {}).get("port")
        check(port in names or port in numbers, f"{probe} names a declared port ({port})")
    for p in svc["spec"]["ports"]:
        t = p.get("targetPort", p["port"])
        check(t in names or t in numbers, f"the Service's port {p['port']} targets a declared one")
    cmd = " ".join(c.get("command", []))
    drain = re.search(r"--drain-seconds (\d+)", cmd)
    grace = pod["spec"].get("terminationGracePeriodSeconds", 30)
    check(drain is None or grace > int(drain.group(1)),
          f"the grace period ({grace} s) outlasts the drain")
    mounts = {m["name"] for m in c.get("volumeMounts", [])}
    volumes = {v["name"] for v in pod["spec"].get("volumes", [])}
    check(mounts <= volumes, "every volume mount names a volume")
print(f"{len(failures)} failure(s)")
sys.exit(1 if failures else 0)
