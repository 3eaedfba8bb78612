"""A thin typed client of the sgalign service (gRPC, package sgalign.v1).

    from sgalign_client import Client, scene_from_arrays
    with Client("127.0.0.1:50051") as client:
        src = client.upload(scene_from_arrays(points, ids, labels))     # "sha256:..."
        alignment = client.align(src, ref, top_k=3)                     # Alignment
        registration = client.register(src, ref)                        # .transform: (4, 4)
        mosaic = client.mosaic([a, b, c], progress=print)               # .poses: (N, 4, 4)
        changes = client.changes(reference, rescan)                     # .objects, .counts

Every call raises SgalignError (with the gRPC status code) when the server refuses it; the job
calls submit a job, wait for it (reporting progress) and return its result as numpy arrays.
The options are AlignOptions / RegisterOptions fields (proto/sgalign/v1/sgalign.proto), given
as keyword arguments; unset ones take the service's defaults.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Callable, Dict, List, Optional, Sequence, Tuple, Union

import grpc
import numpy as np

from sgalign.v1 import sgalign_pb2, sgalign_pb2_grpc

SceneLike = Union[str, sgalign_pb2.SceneGraph]  # a scene ref ("sha256:...") or a whole scene
Progress = Callable[["JobProgress"], None]

_TERMINAL = (sgalign_pb2.JOB_STATE_SUCCEEDED, sgalign_pb2.JOB_STATE_FAILED,
             sgalign_pb2.JOB_STATE_CANCELLED)


class SgalignError(Exception):
    """A call the service refused or a job that did not succeed. `code` is the grpc.StatusCode
    (INVALID_ARGUMENT, NOT_FOUND, RESOURCE_EXHAUSTED, UNAUTHENTICATED, ...)."""

    def __init__(self, code: grpc.StatusCode, message: str, job_id: str = ""):
        super().__init__(f"{code.name}: {message}")
        self.code = code
        self.message = message
        self.job_id = job_id


@dataclasses.dataclass(frozen=True)
class JobProgress:
    job_id: str
    state: str        # "QUEUED", "RUNNING", "SUCCEEDED", "FAILED", "CANCELLED"
    done: int         # e.g. mosaic pairs registered
    total: int        # 0 while unknown


@dataclasses.dataclass
class Alignment:
    """Node matching of a source scene against a reference scene (AlignResult)."""
    src_ids: np.ndarray            # (K,) int32: the one-to-one assignment, by source id
    ref_ids: np.ndarray            # (K,) int32
    scores: np.ndarray             # (K,) float32 cosine similarities
    consistent: np.ndarray         # (K,) bool: agrees with the verified coarse transform
    candidates: Dict[int, Tuple[np.ndarray, np.ndarray]]  # src id -> (ref ids, scores), top-K
    alignment_score: float         # xi
    overlapping: bool
    coarse_transform: np.ndarray   # (4, 4) source -> reference from object centres
    modalities_used: str           # "P,S,R,A"; "S,R,A" for graph-only scenes
    raw: sgalign_pb2.AlignResult


@dataclasses.dataclass
class OverlapDecision:
    overlapping: bool
    alignment_score: float
    threshold: float
    verified: bool
    raw: sgalign_pb2.OverlapResult


@dataclasses.dataclass
class Registration:
    success: bool
    transform: np.ndarray          # (4, 4) float64, maps the source into the reference frame
    coarse_transform: np.ndarray   # (4, 4)
    inliers: int
    fitness: float
    rmse: float
    seed: str                      # pose_icp, unverified_fit, full_cloud or object_centres
    failure_reason: str
    raw: sgalign_pb2.RegistrationResult


@dataclasses.dataclass
class Mosaic:
    poses: np.ndarray              # (N, 4, 4): scene frame -> origin frame (identity if unplaced)
    placed: np.ndarray             # (N,) bool
    edges: List[Tuple[int, int, Registration]]  # (src index, ref index, registration)
    raw: sgalign_pb2.MosaicResult


@dataclasses.dataclass
class Localization:
    """A scan's pose in a prior map (LocalizeResult)."""
    localized: bool
    pose: np.ndarray               # (4, 4) float64, scan frame -> map frame (identity if not)
    alignment: "Alignment"         # ref ids are map object ids
    registration: "Registration"   # the registration's own answer
    scan_coverage: float           # consistent matches / scan objects
    map_fitness: float             # share of the scan's points on the map under `pose`
    map_refined: bool              # the pose was refined on the whole map
    map_sources: Dict[int, List[Tuple[int, int]]]  # mosaic maps: map id -> [(scene, object id)]
    raw: sgalign_pb2.LocalizeResult


@dataclasses.dataclass
class ObjectChange:
    """One object of a changes job (ObjectChange): its class and ids in both scans."""
    change: str                    # unchanged, moved, removed, added, relabelled
    reference_id: Optional[int]    # None for added
    rescan_id: Optional[int]       # None for removed
    reference_label: str
    rescan_label: str
    motion: np.ndarray             # (4, 4) moved: reference frame, where it was -> where it is


@dataclasses.dataclass
class Changes:
    """A rescan against its reference scan (ChangesResult)."""
    registered: bool
    transform: np.ndarray          # (4, 4) rescan -> reference, refined on the objects in place
    objects: List[ObjectChange]
    counts: Dict[str, int]         # per class
    registration: "Registration"
    raw: sgalign_pb2.ChangesResult


def _matrix(transform: sgalign_pb2.Transform) -> np.ndarray:
    if len(transform.m) != 16:
        return np.eye(4)
    return np.asarray(transform.m, dtype=np.float64).reshape(4, 4)  # row-major


def _alignment(r: sgalign_pb2.AlignResult) -> Alignment:
    a = r.assignment
    return Alignment(
        src_ids=np.array([m.src_id for m in a], dtype=np.int32),
        ref_ids=np.array([m.ref_id for m in a], dtype=np.int32),
        scores=np.array([m.score for m in a], dtype=np.float32),
        consistent=np.array([m.consistent for m in a], dtype=bool),
        candidates={m.src_id: (np.array([c.ref_id for c in m.candidates], dtype=np.int32),
                               np.array([c.score for c in m.candidates], dtype=np.float32))
                    for m in r.matches},
        alignment_score=r.alignment_score, overlapping=r.overlapping,
        coarse_transform=_matrix(r.verification.coarse_transform),
        modalities_used=r.modalities_used, raw=r)


def _registration(r: sgalign_pb2.RegistrationResult) -> Registration:
    return Registration(success=r.success, transform=_matrix(r.transform),
                        coarse_transform=_matrix(r.coarse_transform), inliers=r.inliers,
                        fitness=r.fitness, rmse=r.rmse, seed=r.seed,
                        failure_reason=r.failure_reason, raw=r)


def _mosaic(r: sgalign_pb2.MosaicResult) -> Mosaic:
    poses = np.stack([_matrix(p.pose) if p.placed else np.eye(4) for p in r.poses]) \
        if r.poses else np.zeros((0, 4, 4))
    return Mosaic(poses=poses, placed=np.array([p.placed for p in r.poses], dtype=bool),
                  edges=[(e.src_index, e.ref_index, _registration(e.registration))
                         for e in r.edges], raw=r)


def _localization(r: sgalign_pb2.LocalizeResult) -> Localization:
    return Localization(
        localized=r.localized, pose=_matrix(r.pose), alignment=_alignment(r.alignment),
        registration=_registration(r.registration), scan_coverage=r.scan_coverage,
        map_fitness=r.map_fitness, map_refined=r.map_refined,
        map_sources={m.map_id: [(s.scene_index, s.object_id) for s in m.sources]
                     for m in r.map_objects_sources}, raw=r)


def _changes(r: sgalign_pb2.ChangesResult) -> Changes:
    def name(c: int) -> str:
        return sgalign_pb2.ChangeClass.Name(c)[len("CHANGE_CLASS_"):].lower()
    objects = [ObjectChange(
        change=name(o.change),
        reference_id=o.reference_id if o.HasField("reference_id") else None,
        rescan_id=o.rescan_id if o.HasField("rescan_id") else None,
        reference_label=o.reference_label, rescan_label=o.rescan_label,
        motion=_matrix(o.motion) if o.HasField("motion") else np.eye(4)) for o in r.objects]
    counts = {k: getattr(r.counts, k) for k in
              ("unchanged", "moved", "removed", "added", "relabelled")}
    return Changes(registered=r.registered, transform=_matrix(r.transform), objects=objects,
                   counts=counts, registration=_registration(r.registration), raw=r)


def _scene_input(scene: SceneLike) -> sgalign_pb2.SceneInput:
    if isinstance(scene, str):
        return sgalign_pb2.SceneInput(scene_ref=scene)
    return sgalign_pb2.SceneInput(scene=scene)


class Client:
    """A connection to one sgalign server. Thread-safe (a gRPC channel is)."""

    def __init__(self, server: str = "127.0.0.1:50051", token: Optional[str] = None,
                 tls_ca_file: Optional[str] = None, call_timeout: float = 60.0,
                 max_message_mb: int = 256):
        options = [("grpc.max_send_message_length", max_message_mb << 20),
                   ("grpc.max_receive_message_length", max_message_mb << 20)]
        if tls_ca_file:
            with open(tls_ca_file, "rb") as f:
                credentials = grpc.ssl_channel_credentials(root_certificates=f.read())
            self._channel = grpc.secure_channel(server, credentials, options)
        else:
            self._channel = grpc.insecure_channel(server, options)
        self._stub = sgalign_pb2_grpc.SceneAlignmentStub(self._channel)
        self._metadata = [("authorization", f"Bearer {token}")] if token else []
        self._timeout = call_timeout

    def close(self) -> None:
        self._channel.close()

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _call(self, method, request, timeout: Optional[float] = None):
        try:
            return method(request, timeout=timeout or self._timeout, metadata=self._metadata)
        except grpc.RpcError as e:
            raise SgalignError(e.code(), e.details() or "") from None

    # --- scenes ----------------------------------------------------------------------------

    def upload(self, scene: sgalign_pb2.SceneGraph) -> str:
        """Stores a scene once (content-addressed); returns its ref "sha256:<hex>"."""
        return self._call(self._stub.UploadScene,
                          sgalign_pb2.UploadSceneRequest(scene=scene)).scene_ref

    def get_scene(self, scene_ref: str, include_scene: bool = False
                  ) -> sgalign_pb2.GetSceneResponse:
        return self._call(self._stub.GetScene, sgalign_pb2.GetSceneRequest(
            scene_ref=scene_ref, include_scene=include_scene))

    # --- jobs ------------------------------------------------------------------------------

    def submit(self, spec: sgalign_pb2.JobSpec, idempotency_key: str = "",
               timeout_s: Optional[float] = None) -> str:
        """Submits a job (validated, stored, queued); returns its id."""
        request = sgalign_pb2.SubmitJobRequest(spec=spec, idempotency_key=idempotency_key)
        if timeout_s is not None:
            request.timeout.FromNanoseconds(int(timeout_s * 1e9))
        return self._call(self._stub.SubmitJob, request).job_id

    def get_job(self, job_id: str) -> sgalign_pb2.Job:
        return self._call(self._stub.GetJob, sgalign_pb2.GetJobRequest(job_id=job_id))

    def cancel(self, job_id: str) -> sgalign_pb2.Job:
        return self._call(self._stub.CancelJob, sgalign_pb2.CancelJobRequest(job_id=job_id))

    def wait(self, job_id: str, progress: Optional[Progress] = None,
             timeout_s: Optional[float] = None) -> sgalign_pb2.Job:
        """Follows a job's progress stream until it ends; calls `progress` on every change.
        Returns the succeeded job; raises SgalignError for a failed or cancelled one (the job's
        error code) and DEADLINE_EXCEEDED when timeout_s passes first (the job goes on)."""
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        job = None
        while job is None or job.state not in _TERMINAL:
            left = None if deadline is None else deadline - time.monotonic()
            if left is not None and left <= 0:
                raise SgalignError(grpc.StatusCode.DEADLINE_EXCEEDED,
                                   f"job {job_id} still {_state(job)} after {timeout_s} s",
                                   job_id)
            try:
                for job in self._stub.StreamJobProgress(
                        sgalign_pb2.StreamJobProgressRequest(job_id=job_id), timeout=left,
                        metadata=self._metadata):
                    if progress is not None:
                        progress(JobProgress(job.job_id, _state(job), job.progress.done,
                                             job.progress.total))
            except grpc.RpcError as e:
                if e.code() != grpc.StatusCode.DEADLINE_EXCEEDED:
                    raise SgalignError(e.code(), e.details() or "", job_id) from None
        if job.state != sgalign_pb2.JOB_STATE_SUCCEEDED:
            code = grpc.StatusCode.CANCELLED
            for c in grpc.StatusCode:
                if c.value[0] == job.error.code:
                    code = c
            raise SgalignError(code, job.error.message or _state(job), job_id)
        return job

    def run(self, spec: sgalign_pb2.JobSpec, progress: Optional[Progress] = None,
            timeout_s: Optional[float] = None) -> sgalign_pb2.JobResult:
        """submit + wait: the succeeded job's result."""
        return self.wait(self.submit(spec), progress, timeout_s).result

    # --- the job kinds -----------------------------------------------------------------------

    def align(self, source: SceneLike, reference: SceneLike, progress: Optional[Progress] = None,
              **options) -> Alignment:
        """Node matching (AlignOptions as keywords: top_k, verify, min_similarity, ...)."""
        spec = sgalign_pb2.JobSpec(align=sgalign_pb2.AlignJob(
            source=_scene_input(source), reference=_scene_input(reference),
            options=sgalign_pb2.AlignOptions(**options)))
        return _alignment(self.run(spec, progress).align)

    def overlap(self, source: SceneLike, reference: SceneLike,
                progress: Optional[Progress] = None, **options) -> OverlapDecision:
        """Do the two scenes overlap? (AlignOptions as keywords, e.g. overlap_threshold)."""
        spec = sgalign_pb2.JobSpec(overlap=sgalign_pb2.OverlapJob(
            source=_scene_input(source), reference=_scene_input(reference),
            options=sgalign_pb2.AlignOptions(**options)))
        r = self.run(spec, progress).overlap
        return OverlapDecision(overlapping=r.overlapping, alignment_score=r.alignment_score,
                               threshold=r.threshold, verified=r.verification.verified, raw=r)

    def register(self, source: SceneLike, reference: SceneLike,
                 progress: Optional[Progress] = None, align: Optional[dict] = None,
                 **options) -> Registration:
        """The rigid transform source -> reference (RegisterOptions as keywords, e.g.
        method=sgalign_pb2.REGISTRATION_METHOD_FULL_CLOUD; `align` the AlignOptions)."""
        spec = sgalign_pb2.JobSpec(registration=sgalign_pb2.RegisterJob(
            source=_scene_input(source), reference=_scene_input(reference),
            options=sgalign_pb2.RegisterOptions(align=sgalign_pb2.AlignOptions(**(align or {})),
                                                **options)))
        return _registration(self.run(spec, progress).registration)

    def mosaic(self, scenes: Sequence[SceneLike], progress: Optional[Progress] = None,
               origin_index: int = 0, registration: Optional[dict] = None,
               timeout_s: Optional[float] = None) -> Mosaic:
        """A pose per scene in the frame of scenes[origin_index]; progress counts the pairs."""
        spec = sgalign_pb2.JobSpec(mosaic=sgalign_pb2.MosaicJob(
            scenes=[_scene_input(s) for s in scenes],
            options=sgalign_pb2.MosaicOptions(
                origin_index=origin_index,
                registration=sgalign_pb2.RegisterOptions(**(registration or {})))))
        return _mosaic(self.run(spec, progress, timeout_s).mosaic)

    def localize(self, scan: SceneLike, map_scene: Optional[SceneLike] = None,
                 mosaic_job_id: str = "", progress: Optional[Progress] = None,
                 registration: Optional[dict] = None, **options) -> Localization:
        """The scan's pose in a prior map: a scene (map_scene) or a mosaic job that succeeded
        (mosaic_job_id). LocalizeOptions as keywords (top_k, refine_on_map, fuse_distance);
        `registration` the RegisterOptions."""
        if (map_scene is None) == (not mosaic_job_id):
            raise ValueError("localize: give either map_scene or mosaic_job_id")
        prior = (sgalign_pb2.LocalizationMap(mosaic_job_id=mosaic_job_id) if mosaic_job_id
                 else sgalign_pb2.LocalizationMap(scene=_scene_input(map_scene)))
        spec = sgalign_pb2.JobSpec(localize=sgalign_pb2.LocalizeJob(
            scan=_scene_input(scan), map=prior,
            options=sgalign_pb2.LocalizeOptions(
                registration=sgalign_pb2.RegisterOptions(**(registration or {})), **options)))
        return _localization(self.run(spec, progress).localize)

    def changes(self, reference: SceneLike, rescan: SceneLike,
                progress: Optional[Progress] = None, registration: Optional[dict] = None,
                **options) -> Changes:
        """What changed since the reference scan: every object unchanged, moved (with its
        motion), removed, added or relabelled. ChangeDetectionOptions as keywords (e.g.
        moved_min_agreement=0.6); `registration` the RegisterOptions."""
        spec = sgalign_pb2.JobSpec(changes=sgalign_pb2.ChangesJob(
            reference=_scene_input(reference), rescan=_scene_input(rescan),
            options=sgalign_pb2.ChangeDetectionOptions(
                registration=sgalign_pb2.RegisterOptions(**(registration or {})), **options)))
        return _changes(self.run(spec, progress).changes)


def _state(job: Optional[sgalign_pb2.Job]) -> str:
    if job is None:
        return "UNKNOWN"
    return sgalign_pb2.JobState.Name(job.state).replace("JOB_STATE_", "")
