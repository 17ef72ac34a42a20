"""The OpenAPI document the daemon serves (GET /api/v1/openapi.json), checked with Debian's
python3-jsonschema: its structure (OpenAPI 3.1: every operation's responses described, path
parameters declared, every $ref resolving), every schema a valid JSON Schema 2020-12, and the
daemon's answers valid against them. (Debian packages no OpenAPI meta-schema validator, so the
structure is checked here, against the rules of the OpenAPI 3.1 specification it uses.)"""
from __future__ import annotations

import re
from typing import Any, Dict, Iterator, Tuple

import pytest
import requests
from jsonschema import Draft202012Validator

import demd
from conftest import Daemon

METHODS = {"get", "put", "post", "delete", "patch", "head", "options", "trace"}


@pytest.fixture(scope="module")
def doc(daemon: Daemon) -> Dict[str, Any]:
    return demd.Client(daemon.url).openapi()


def refs(node: Any, at: str = "#") -> Iterator[Tuple[str, str]]:
    if isinstance(node, dict):
        for k, v in node.items():
            if k == "$ref" and isinstance(v, str):
                yield at, v
            else:
                yield from refs(v, f"{at}/{k}")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from refs(v, f"{at}/{i}")


def resolve(doc: Dict[str, Any], ref: str) -> Any:
    assert ref.startswith("#/"), ref
    node: Any = doc
    for t in ref[2:].split("/"):
        node = node[t.replace("~1", "/").replace("~0", "~")]
    return node


def validator(doc: Dict[str, Any], name: str) -> Draft202012Validator:
    """A validator of components/schemas/NAME with the document's refs resolvable."""
    return Draft202012Validator({"$ref": f"#/components/schemas/{name}", "components": doc["components"]})


def test_structure(doc: Dict[str, Any]) -> None:
    assert re.match(r"^3\.1\.\d+$", doc["openapi"])
    assert doc["info"]["title"] and doc["info"]["version"]
    for at, ref in refs(doc):
        resolve(doc, ref)  # raises KeyError on a dangling one
    op_ids = set()
    for path, item in doc["paths"].items():
        assert path.startswith("/api/v1/")
        in_path = set(re.findall(r"\{([^}]+)\}", path))
        for method, op in item.items():
            if method not in METHODS:
                continue
            assert op["operationId"] not in op_ids
            op_ids.add(op["operationId"])
            declared = set()
            for p in item.get("parameters", []) + op.get("parameters", []):
                p = resolve(doc, p["$ref"]) if "$ref" in p else p
                assert p["in"] in ("path", "query", "header", "cookie")
                if p["in"] == "path":
                    assert p["required"] is True
                    declared.add(p["name"])
            assert declared == in_path, f"{method} {path}"
            assert op["responses"], f"{method} {path}"
            for code, r in op["responses"].items():
                assert re.match(r"^([1-5][0-9][0-9]|default)$", code)
                r = resolve(doc, r["$ref"]) if "$ref" in r else r
                assert r["description"]
                for media in r.get("content", {}).values():
                    assert "schema" in media


def test_every_schema_is_valid_json_schema_2020_12(doc: Dict[str, Any]) -> None:
    for name, s in doc["components"]["schemas"].items():
        Draft202012Validator.check_schema(s)
    assert len(doc["components"]["schemas"]["Job"]["oneOf"]) >= 2  # one per scene


def test_the_job_schema_judges_jobs_as_the_daemon_does(daemon: Daemon, doc: Dict[str, Any]) -> None:
    from test_client import BAD_JOBS, TINY

    c = demd.Client(daemon.url)
    cat = c.scenes()
    job_schema = dict(cat["schema"])
    job_schema.pop("$schema", None)
    assert job_schema == doc["components"]["schemas"]["Job"]
    v = validator(doc, "Job")
    for good in (TINY, *(c.default_job(s) for s in ("earth_pressure", "box_settle", "triaxial", "biaxial"))):
        assert not list(v.iter_errors(good))
    # the schema cannot state the checks across fields; every other bad job it refuses
    for bad in BAD_JOBS:
        local = demd.check_submission(bad, cat)
        across = local and all(e["pointer"] in ("/params/r_max", "/params/box", "/params/box/0", "/params/height",
                                                "/params/length", "/numerics/dt", "/numerics/contact_damping",
                                                "/numerics/preset") for e in local["errors"])
        # (and priority 1.0: JSON Schema's integer takes it, the daemon takes an integer literal)
        if not across and bad != {"scene": "box_settle", "priority": 1.0}:
            assert list(v.iter_errors(bad)), bad


def test_answers_match_the_document(daemon: Daemon, doc: Dict[str, Any]) -> None:
    c = demd.Client(daemon.url)
    from test_client import SMALL_EP

    job = c.submit(SMALL_EP)
    c.wait(job["id"], timeout=300)
    base = daemon.url + "/api/v1"
    for path, schema in ((f"/jobs/{job['id']}", "JobRecord"), ("/jobs", "JobList"),
                         (f"/jobs/{job['id']}/series", "Series"), (f"/jobs/{job['id']}/frames", "FrameIndex"),
                         (f"/jobs/{job['id']}/fields/rotation", "GridField"),
                         (f"/jobs/{job['id']}/fields/particles", "ParticlesField"),
                         (f"/jobs/{job['id']}/fields/contacts", "ContactsField"),
                         (f"/jobs/{job['id']}/fields/vortices", "VorticesField"),
                         ("/scenes", "SceneCatalog"), ("/health", "Health"), ("/jobs/0123456789abcdef", "Problem"),
                         ("/jobs?limit=0", "Problem")):
        r = requests.get(base + path, timeout=10)
        errors = [e.message for e in validator(doc, schema).iter_errors(r.json())]
        assert not errors, f"{path}: {errors[:3]}"
    for ev in c.watch(job["id"]):
        msg = {"event": ev.event, "data": ev.data}
        if ev.id is not None:
            msg["id"] = ev.id
        errors = [e.message for e in validator(doc, "Event").iter_errors(msg)]
        assert not errors, f"{msg}: {errors[:3]}"
