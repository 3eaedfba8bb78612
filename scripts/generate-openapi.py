#!/usr/bin/env python3
"""Writes docs/openapi.yaml, the OpenAPI 3 description of the REST facade, from the proto.

The schemas come from the messages of proto/sgalign/v1/sgalign.proto (through the Python stubs
the build generates) in the proto JSON mapping the gateway speaks: lowerCamelCase names, enums as
their names, 64-bit integers as strings, bytes as base64, Duration as "30s", Timestamp as RFC
3339. The routes are the table ROUTES below, which must match service/rest/rest_gateway.cpp: the
test rest_openapi_matches_the_gateway (tests/service/rest) checks the table against the
gateway's source and a running server, and that this file is what the script writes.

    /usr/bin/python3 scripts/generate-openapi.py build/client/python > docs/openapi.yaml
"""

import sys

import yaml

sys.path.insert(0, sys.argv[1] if len(sys.argv) > 1 else "build/client/python")

from google.protobuf import descriptor as pb  # noqa: E402

from sgalign.v1 import sgalign_pb2  # noqa: E402

PACKAGE = "sgalign.v1."

# (method, path, rpc, request message or None, response message or None, query parameters,
#  summary). Query parameters: (name, schema, description).
TIMEOUT = ("timeout", {"type": "string", "example": "30s"},
           "how long the call may take, a duration like 30s or 0.5s")
ROUTES = [
    ("post", "/v1/scenes", "UploadScene", "UploadSceneRequest", "UploadSceneResponse", [],
     "Store a scene graph (content-addressed); returns its ref"),
    ("get", "/v1/scenes/{sceneRef}", "GetScene", None, "GetSceneResponse",
     [("include_scene", {"type": "boolean"}, "return the whole scene graph, not only its summary")],
     "A stored scene's summary, or the whole scene"),
    ("post", "/v1/jobs", "SubmitJob", "SubmitJobRequest", "Job", [],
     "Validate, store and enqueue a job; returns it QUEUED"),
    ("get", "/v1/jobs", "ListJobs", None, "ListJobsResponse",
     [("state", {"type": "string", "example": "running"},
       "only jobs in this state: queued, running, succeeded, failed, cancelled (or JOB_STATE_*)"),
      ("kind", {"type": "string", "example": "mosaic"},
       "only jobs of this kind: align, overlap, register, mosaic, localize, changes (or JOB_KIND_*)"),
      ("page_size", {"type": "integer", "minimum": 0, "maximum": 1000}, "jobs per page [50]"),
      ("page_token", {"type": "string"}, "nextPageToken of the previous page")],
     "The caller's jobs, newest first, without results"),
    ("get", "/v1/jobs/{jobId}", "GetJob", None, "Job", [], "A job, with its result once done"),
    ("get", "/v1/jobs/{jobId}:wait", "WaitJob", None, "Job", [TIMEOUT],
     "Block until the job ends or the timeout passes (then the job as it is)"),
    ("post", "/v1/jobs/{jobId}:wait", "WaitJob", None, "Job", [TIMEOUT],
     "As GET: block until the job ends or the timeout passes"),
    ("post", "/v1/jobs/{jobId}:cancel", "CancelJob", None, "Job", [],
     "End a queued or running job (state CANCELLED)"),
    ("post", "/v1/align", "Align", "AlignJob", "AlignResult", [TIMEOUT],
     "Node matching, synchronously (a job through the same queue)"),
    ("post", "/v1/overlap", "CheckOverlap", "OverlapJob", "OverlapResult", [TIMEOUT],
     "Overlap check, synchronously"),
    ("post", "/v1/register", "Register", "RegisterJob", "RegistrationResult", [TIMEOUT],
     "Registration, synchronously"),
    ("post", "/v1/localize", "Localize", "LocalizeJob", "LocalizeResult", [TIMEOUT],
     "A local scan's pose in a prior map (a scene or a finished mosaic), synchronously"),
    ("post", "/v1/changes", "DetectChanges", "ChangesJob", "ChangesResult", [TIMEOUT],
     "Change detection of a rescan against its reference scan, synchronously"),
    ("get", "/metrics", None, None, None, [], "Prometheus metrics (text format 0.0.4)"),
    ("get", "/healthz", None, None, None, [], "200 while the process runs"),
    ("get", "/readyz", None, None, None, [],
     "200 while the server serves and its backend answers, else 503"),
    ("get", "/viewer", None, None, None, [],
     "The map viewer's page (text/html): /viewer?job=<id> draws that job's scenes"),
    ("get", "/viewer/{file}", None, None, None, [],
     "A file of the map viewer (its script, style and three.js)"),
]

PATH_PARAMETERS = {
    "sceneRef": "the scene's ref, sha256:<hex>",
    "jobId": "the job's id",
    "file": "a file name of the viewer's folder, e.g. viewer.js",
}

HTTP_ERRORS = {
    "400": "INVALID_ARGUMENT (also FAILED_PRECONDITION, OUT_OF_RANGE): the message names the field",
    "401": "UNAUTHENTICATED: a missing or wrong bearer token",
    "404": "NOT_FOUND: an unknown or expired job id or scene ref (or no such route)",
    "409": "ALREADY_EXISTS: an idempotency key reused with another spec",
    "413": "the request body is over the size limit",
    "429": "RESOURCE_EXHAUSTED: a size over a limit, or a full queue (retry later)",
    "499": "CANCELLED",
    "503": "UNAVAILABLE: the backend cannot be reached",
    "504": "DEADLINE_EXCEEDED: a synchronous call's deadline passed",
}

SCALARS = {
    pb.FieldDescriptor.TYPE_DOUBLE: {"type": "number", "format": "double"},
    pb.FieldDescriptor.TYPE_FLOAT: {"type": "number", "format": "float"},
    pb.FieldDescriptor.TYPE_INT64: {"type": "string", "format": "int64"},
    pb.FieldDescriptor.TYPE_UINT64: {"type": "string", "format": "uint64"},
    pb.FieldDescriptor.TYPE_INT32: {"type": "integer", "format": "int32"},
    pb.FieldDescriptor.TYPE_SINT32: {"type": "integer", "format": "int32"},
    pb.FieldDescriptor.TYPE_UINT32: {"type": "integer", "format": "uint32"},
    pb.FieldDescriptor.TYPE_BOOL: {"type": "boolean"},
    pb.FieldDescriptor.TYPE_STRING: {"type": "string"},
    pb.FieldDescriptor.TYPE_BYTES: {"type": "string", "format": "byte"},
}
WELL_KNOWN = {
    "google.protobuf.Duration": {"type": "string", "example": "30s",
                                 "description": "a duration, seconds with an s suffix"},
    "google.protobuf.Timestamp": {"type": "string", "format": "date-time"},
}


def field_schema(field: pb.FieldDescriptor) -> dict:
    if field.type == pb.FieldDescriptor.TYPE_MESSAGE:
        name = field.message_type.full_name
        one = dict(WELL_KNOWN[name]) if name in WELL_KNOWN else {
            "$ref": f"#/components/schemas/{name[len(PACKAGE):]}"}
    elif field.type == pb.FieldDescriptor.TYPE_ENUM:
        one = {"$ref": f"#/components/schemas/{field.enum_type.name}"}
    else:
        one = dict(SCALARS[field.type])
    if field.label == pb.FieldDescriptor.LABEL_REPEATED:
        return {"type": "array", "items": one}
    return one


def message_schema(message: pb.Descriptor) -> dict:
    properties = {field.json_name: field_schema(field) for field in message.fields}
    schema = {"type": "object", "additionalProperties": False, "properties": properties}
    oneofs = [o for o in message.oneofs if not o.name.startswith("_")]  # not proto3 optional
    if oneofs:
        schema["description"] = "; ".join(
            f"at most one of {', '.join(f.json_name for f in o.fields)} ({o.name})"
            for o in oneofs)
    return schema


def schemas() -> dict:
    out = {}
    file = sgalign_pb2.DESCRIPTOR
    for name, enum in file.enum_types_by_name.items():
        out[name] = {"type": "string", "enum": [v.name for v in enum.values]}
    for name, message in file.message_types_by_name.items():
        out[name] = message_schema(message)
    out["Error"] = {
        "type": "object",
        "properties": {"code": {"type": "integer", "description": "google.rpc.Code, e.g. 3"},
                       "status": {"type": "string", "example": "INVALID_ARGUMENT"},
                       "message": {"type": "string"}},
        "required": ["code", "status", "message"]}
    return dict(sorted(out.items()))


def json_content(message: str) -> dict:
    return {"application/json": {"schema": {"$ref": f"#/components/schemas/{message}"}}}


def operation(method, path, rpc, request, response, query, summary) -> dict:
    op = {"summary": summary}
    if rpc:
        op["operationId"] = rpc if method == "get" or rpc != "WaitJob" else "WaitJobPost"
        op["tags"] = ["SceneAlignment"]
    parameters = [{"name": name, "in": "path", "required": True, "schema": {"type": "string"},
                   "description": PATH_PARAMETERS[name]}
                  for name in PATH_PARAMETERS if "{" + name + "}" in path]
    parameters += [{"name": name, "in": "query", "required": False, "schema": schema,
                    "description": description} for name, schema, description in query]
    if parameters:
        op["parameters"] = parameters
    if request:
        op["requestBody"] = {"required": False, "content": json_content(request),
                             "description": f"sgalign.v1.{request} in the proto JSON mapping "
                                            "(an empty body: every field unset)"}
    if response:
        op["responses"] = {"200": {"description": f"sgalign.v1.{response}",
                                   "content": json_content(response)}}
        op["responses"]["default"] = {"$ref": "#/components/responses/Error"}
        op["security"] = [{}, {"bearer": []}]
    elif path.startswith("/viewer"):
        op["responses"] = {
            "200": {"description": "the file", "content": {
                kind: {"schema": {"type": "string"}} for kind in (
                    ["text/html"] if path == "/viewer"
                    else ["application/javascript", "text/css", "text/html"])}},
            "404": {"description": "NOT_FOUND: the server has no viewer files (--viewer-dir), "
                                   "or none of this name", "content": json_content("Error")}}
        op["security"] = [{}]
    else:
        op["responses"] = {"200": {"description": "ok", "content": {"text/plain": {
            "schema": {"type": "string"}}}}}
        if path == "/readyz":
            op["responses"]["503"] = {"description": "starting, stopping, or the backend is "
                                      "unreachable", "content": {"text/plain": {
                                          "schema": {"type": "string"}}}}
        op["security"] = [{}]
    return op


def document() -> dict:
    paths = {}
    for route in ROUTES:
        paths.setdefault(route[1], {})[route[0]] = operation(*route)
    return {
        "openapi": "3.0.3",
        "info": {
            "title": "sgalign REST facade (sgalign.v1.SceneAlignment)",
            "version": "v1",
            "description": "The REST/JSON facade of sgalign-server: the same handlers as the "
                           "gRPC service, in the proto JSON mapping. Generated from "
                           "proto/sgalign/v1/sgalign.proto by scripts/generate-openapi.py; the "
                           "proto's comments are the reference (docs/api.md)."},
        "servers": [{"url": "http://127.0.0.1:8080", "description": "sgalign-server's default "
                     "--rest-listen"}],
        "paths": paths,
        "components": {
            "securitySchemes": {"bearer": {
                "type": "http", "scheme": "bearer",
                "description": "required on /v1/ paths when the server has tokens "
                               "(--token-file); docs/service.md, Authentication"}},
            "responses": {"Error": {
                "description": "an error, its HTTP status from the gRPC code: " + "; ".join(
                    f"{code} {text}" for code, text in HTTP_ERRORS.items()),
                "content": json_content("Error")}},
            "schemas": schemas()},
    }


class _PlainDumper(yaml.SafeDumper):
    """Writes a shared value out at every use (no &anchors and *aliases)."""

    def ignore_aliases(self, data) -> bool:
        return True


def main() -> int:
    sys.stdout.write("# Generated by scripts/generate-openapi.py from proto/sgalign/v1/"
                     "sgalign.proto; do not edit.\n")
    yaml.dump(document(), sys.stdout, Dumper=_PlainDumper, sort_keys=False, width=100,
              allow_unicode=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
