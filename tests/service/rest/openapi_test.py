"""docs/openapi.yaml against the REST gateway: the file is what scripts/generate-openapi.py makes
from the proto; its paths and methods are exactly the routes service/rest/rest_gateway.cpp
registers; on a real sgalign-server every documented operation is routed (no "no route" 404),
the GETs answer 200 on real ids with only the documented fields, and an undocumented path is
the gateway's "no route" 404.

    openapi_test.py SGALIGN_SERVER SOURCE_ROOT STUBS_DIR
"""

import json
import os
import re
import subprocess
import sys
import unittest
import urllib.error
import urllib.request

import yaml

SERVER_BINARY, SOURCE_ROOT, STUBS = sys.argv[1:4]
del sys.argv[1:4]
sys.path.insert(0, os.path.join(SOURCE_ROOT, "tests", "support"))

from sgalign_server import SgalignServer  # noqa: E402

OPENAPI = os.path.join(SOURCE_ROOT, "docs", "openapi.yaml")
GATEWAY = os.path.join(SOURCE_ROOT, "service", "rest", "rest_gateway.cpp")


def documented_operations(doc):
    return {(method.upper(), path) for path, ops in doc["paths"].items() for method in ops}


def template(path):
    """A path with its parameters blanked: /v1/jobs/{jobId}:wait -> /v1/jobs/{}:wait."""
    return re.sub(r"\{[^}]+\}", "{}", path)


def gateway_routes():
    """(METHOD, path template) of every s.Get / s.Post / ... in the gateway's source, the
    capture groups of its regex routes turned into {}."""
    with open(GATEWAY, encoding="utf-8") as f:
        source = f.read()
    routes = set()
    for method, raw, plain in re.findall(
            r'\bs\.(Get|Post|Put|Patch|Delete|Options)\(\s*(?:R"\((.*?)\)"|"([^"]*)")', source):
        routes.add((method.upper(), re.sub(r"\([^)]*\)", "{}", raw or plain)))
    return routes


def request(url, method="GET", body=None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, method=method,
                                 headers={"Content-Type": "application/json"})
    try:
        with urllib.request.urlopen(req, timeout=120) as response:
            return response.status, response.read().decode()
    except urllib.error.HTTPError as e:
        return e.code, e.read().decode()


def small_scene():
    objects = []
    for i, (label, x) in enumerate([("chair", 0.0), ("table", 1.5), ("lamp", 3.0)], start=1):
        xyz = [v for p in range(64) for v in (x + 0.01 * (p % 8), 0.01 * (p // 8), 0.3 * i)]
        objects.append({"id": i, "label": label, "points": {"xyz": xyz}})
    return {"sceneId": "openapi-test", "objects": objects,
            "relationships": [{"subjectId": 1, "objectId": 2, "predicate": 6}]}


class OpenApiTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        with open(OPENAPI, encoding="utf-8") as f:
            cls.text = f.read()
        cls.doc = yaml.safe_load(cls.text)

    def test_the_document_is_what_the_generator_makes_from_the_proto(self):
        generated = subprocess.run(
            ["/usr/bin/python3", os.path.join(SOURCE_ROOT, "scripts", "generate-openapi.py"),
             STUBS], check=True, capture_output=True, text=True).stdout
        self.assertEqual(generated, self.text,
                         "docs/openapi.yaml is stale: /usr/bin/python3 scripts/generate-openapi.py "
                         "build/client/python > docs/openapi.yaml")
        self.assertTrue(self.doc["openapi"].startswith("3."))

    def test_documented_paths_are_the_gateways_routes(self):
        documented = {(m, template(p)) for m, p in documented_operations(self.doc)}
        routes = gateway_routes()
        self.assertGreaterEqual(len(routes), 14)
        self.assertEqual(routes - documented, set(), "routes the document lacks")
        self.assertEqual(documented - routes, set(), "documented paths the gateway lacks")

    def test_every_schema_reference_resolves(self):
        names = set(self.doc["components"]["schemas"])
        refs = set(re.findall(r"#/components/schemas/(\w+)", self.text))
        self.assertEqual(refs - names, set())

    def test_a_real_server_serves_every_documented_operation(self):
        schemas = self.doc["components"]["schemas"]
        with SgalignServer(SERVER_BINARY) as server:
            base = server.rest_url
            status, body = request(base + "/v1/scenes", "POST", {"scene": small_scene()})
            self.assertEqual(status, 200, body)
            scene_ref = json.loads(body)["sceneRef"]
            spec = {"align": {"source": {"sceneRef": scene_ref},
                              "reference": {"sceneRef": scene_ref}}}
            status, body = request(base + "/v1/jobs", "POST", {"spec": spec})
            self.assertEqual(status, 200, body)
            job_id = json.loads(body)["jobId"]
            bodies = {"/v1/scenes": {"scene": small_scene()}, "/v1/jobs": {"spec": spec},
                      "/v1/align": spec["align"], "/v1/overlap": spec["align"],
                      "/v1/register": {"source": spec["align"]["source"],
                                       "reference": spec["align"]["reference"]}}
            for method, path in sorted(documented_operations(self.doc)):
                with self.subTest(method=method, path=path):
                    url = base + (path.replace("{sceneRef}", scene_ref)
                                  .replace("{jobId}", job_id).replace("{file}", "viewer.js"))
                    if path.endswith(":wait"):
                        url += "?timeout=60s"
                    status, text = request(url, method,
                                           bodies.get(path) if method == "POST" else None)
                    self.assertNotIn("no route", text)
                    op = self.doc["paths"][path][method.lower()]
                    if str(status) not in op["responses"]:
                        # Only an operation with a documented error answer may give another
                        # status, and then with the documented Error body.
                        self.assertIn("default", op["responses"], (status, text))
                        self.assertEqual(set(json.loads(text)), {"code", "status", "message"})
                    if method == "GET" and path.startswith("/v1/"):
                        self.assertEqual(status, 200, text)
                        schema = op["responses"]["200"]["content"]["application/json"]["schema"]
                        name = schema["$ref"].rsplit("/", 1)[1]
                        fields = set(json.loads(text)) - set(schemas[name]["properties"])
                        self.assertEqual(fields, set(), f"fields {name} does not document")
            status, text = request(base + "/v1/nowhere")
            self.assertEqual(status, 404)
            self.assertIn("no route", text)


if __name__ == "__main__":
    unittest.main(verbosity=2)
