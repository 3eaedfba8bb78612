"""The Python client (client/python, package sgalign_client) against a real sgalign-server: the
generated tiny benchmark's sub-scans uploaded from numpy arrays, every job kind, progress, the
results as numpy arrays, and the errors a user sees.

    python_client_test.py SGALIGN_SERVER BENCHMARK_DIR SOURCE_ROOT STUBS_DIR
"""

import json
import math
import os
import sys
import tempfile
import unittest

import numpy as np

SERVER_BINARY, BENCHMARK, SOURCE_ROOT, STUBS = sys.argv[1:5]
del sys.argv[1:5]
sys.path[:0] = [os.path.join(SOURCE_ROOT, "client", "python"), STUBS,
                os.path.join(SOURCE_ROOT, "tests", "support")]

import grpc  # noqa: E402

from sgalign_client import (Client, SgalignError, arrays_from_subscan_npy,  # noqa: E402
                            graph_from_arrays, points_of, read_scene_json, scene_from_arrays,
                            sgalign_pb2, write_scene_json)
from sgalign_server import SgalignServer  # noqa: E402

SUBSCENES = os.path.join(BENCHMARK, "subscenes")


def first_line_pair(name):
    with open(os.path.join(SUBSCENES, name)) as f:
        return json.load(f)[0]


def load_scene(scan):
    """A sub-scan of the benchmark: points from its data.npy, labels, attributes and
    relationships from the 3DSSG files next to it, as a numpy user would assemble them."""
    columns = arrays_from_subscan_npy(os.path.join(SUBSCENES, "scenes", scan, "data.npy"))
    with open(os.path.join(SUBSCENES, "objects_test.json")) as f:
        objects = next(s for s in json.load(f)["scans"] if s["scan"] == scan)["objects"]
    with open(os.path.join(SUBSCENES, "relationships_test.json")) as f:
        rels = [r[:3] for s in json.load(f)["scans"] if s["scan"] == scan
                for r in s["relationships"]]
    return scene_from_arrays(
        columns["points"], columns["object_ids"],
        labels={int(o["id"]): o["label"] for o in objects},
        rgb=columns["rgb"],
        attributes={int(o["id"]): o["attributes"] for o in objects},
        relationships=np.array(rels, dtype=np.int64).reshape(-1, 3), scene_id=scan)


def load_scan(scan):
    """A whole scan: its labelled PLY (binary little endian: x y z float, r g b uchar, objectId
    globalId ushort, NYU40 Eigen13 RIO27 uchar) and the labels of 3DSSG/objects.json."""
    with open(os.path.join(BENCHMARK, "3RScan", scan, "labels.instances.align.annotated.v2.ply"),
              "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    vertex = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"), ("green", "u1"),
                       ("blue", "u1"), ("objectId", "<u2"), ("globalId", "<u2"), ("NYU40", "u1"),
                       ("Eigen13", "u1"), ("RIO27", "u1")])
    v = np.frombuffer(data, dtype=vertex, offset=end)
    with open(os.path.join(BENCHMARK, "3DSSG", "objects.json")) as f:
        objects = next(s for s in json.load(f)["scans"] if s["scan"] == scan)["objects"]
    labels = {int(o["id"]): o["label"] for o in objects}
    keep = np.isin(v["objectId"], list(labels))
    points = np.stack([v["x"], v["y"], v["z"]], axis=1)[keep]
    return scene_from_arrays(points, v["objectId"][keep].astype(np.int64), labels=labels,
                             scene_id=scan)


class PythonClientTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = SgalignServer(SERVER_BINARY)
        cls.client = Client(cls.server.grpc_address)
        cls.pair = first_line_pair("anchors_test.json")
        cls.far = first_line_pair("nonoverlapping_test.json")
        cls.scenes = {s: load_scene(s) for s in
                      {cls.pair["src"], cls.pair["ref"], cls.far["src"], cls.far["ref"]}}
        cls.refs = {s: cls.client.upload(g) for s, g in cls.scenes.items()}

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        cls.server.stop()

    def test_upload_is_content_addressed(self):
        scan = self.pair["src"]
        self.assertRegex(self.refs[scan], r"^sha256:[0-9a-f]{64}$")
        self.assertEqual(self.client.upload(self.scenes[scan]), self.refs[scan])
        summary = self.client.get_scene(self.refs[scan])
        self.assertEqual(summary.num_objects, len(self.scenes[scan].objects))

    def test_align_matches_the_shared_objects(self):
        a = self.client.align(self.refs[self.pair["src"]], self.refs[self.pair["ref"]], top_k=3)
        self.assertEqual(a.src_ids.dtype, np.int32)
        self.assertEqual(a.src_ids.shape, a.ref_ids.shape)
        self.assertEqual(a.scores.shape, a.src_ids.shape)
        self.assertTrue(a.overlapping)
        self.assertEqual(a.coarse_transform.shape, (4, 4))
        self.assertTrue(all(len(ids) <= 3 for ids, _ in a.candidates.values()))
        # Sub-scans of one scan share instance ids: an assigned pair is right when they agree.
        anchors = set(self.pair["anchorIds"])
        on_anchors = [(s, r) for s, r in zip(a.src_ids, a.ref_ids) if s in anchors]
        correct = sum(1 for s, r in on_anchors if s == r)
        self.assertGreaterEqual(correct, 0.7 * len(anchors), (on_anchors, sorted(anchors)))

    def graph_only(self, scan):
        """The sub-scan as a scene-graph builder reports it: labels, attributes, relationships
        and each object's centroid, no points."""
        g = self.scenes[scan]
        return graph_from_arrays(
            [o.id for o in g.objects], [o.label for o in g.objects],
            centroids=np.array([points_of(o.points).mean(axis=0) for o in g.objects]),
            relationships=np.array([[r.subject_id, r.object_id, r.predicate]
                                    for r in g.relationships], dtype=np.int64).reshape(-1, 3),
            attributes={o.id: {a.kind: list(a.words) for a in o.attributes} for o in g.objects},
            scene_id=scan + "-graph")

    def test_graph_only_scenes_are_matched_on_their_graphs(self):
        src, ref = self.graph_only(self.pair["src"]), self.graph_only(self.pair["ref"])
        self.assertFalse(any(len(o.points.xyz) for o in src.objects))
        a = self.client.align(src, ref)
        self.assertEqual(a.modalities_used, "S,R,A")
        anchors = set(self.pair["anchorIds"])
        correct = sum(1 for s, r in zip(a.src_ids, a.ref_ids) if s in anchors and s == r)
        wrong = sum(1 for s, r in zip(a.src_ids, a.ref_ids) if s in anchors and s != r)
        top1 = sum(1 for s in anchors if s in a.candidates and a.candidates[s][0][0] == s)
        # The ranking finds the shared objects; the assignment keeps only pairs above the
        # graph-only floor (0.7), so it assigns fewer of them, and hardly a wrong one.
        self.assertGreaterEqual(top1, 0.7 * len(anchors))
        self.assertGreaterEqual(correct, 0.4 * len(anchors))
        self.assertLessEqual(wrong, 1, (correct, wrong, top1))
        r = self.client.register(src, ref)
        self.assertEqual(r.seed, "object_centres")
        if r.success:  # the sub-scans share the scan's frame; centres of partial views are
            # decimetres apart (docs/results.md, "Graph-only scenes": 17-20 cm on test)
            self.assertLess(np.linalg.norm(r.transform[:3, 3]), 0.5)

    def test_overlap_tells_the_pairs_apart(self):
        near = self.client.overlap(self.refs[self.pair["src"]], self.refs[self.pair["ref"]])
        far = self.client.overlap(self.refs[self.far["src"]], self.refs[self.far["ref"]])
        self.assertTrue(near.overlapping)
        self.assertFalse(far.overlapping)
        self.assertAlmostEqual(near.threshold, 0.6, places=5)

    def test_register_recovers_the_shared_frame(self):
        # The tiny benchmark's sub-scans of a scan are in the scan's frame: the transform is
        # the identity, up to the registration's error.
        r = self.client.register(self.scenes[self.pair["src"]], self.refs[self.pair["ref"]])
        self.assertTrue(r.success, r.failure_reason)
        self.assertEqual(r.transform.shape, (4, 4))
        rotation = r.transform[:3, :3]
        angle = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(rotation) - 1) / 2))))
        self.assertLess(angle, 2.0)
        self.assertLess(np.linalg.norm(r.transform[:3, 3]), 0.05)
        np.testing.assert_allclose(r.transform[3], [0, 0, 0, 1])

    def test_changes_of_a_rescan_name_every_object(self):
        # A test room's first rescan against its reference scan (whole scans, the rescan in its
        # own frame), against the truth of 3RScan.json: nearly every object in its true class.
        with open(os.path.join(BENCHMARK, "3RScan", "3RScan.json")) as f:
            room = next(e for e in json.load(f) if e["type"] == "test" and e["scans"])
        rescan = room["scans"][0]
        reference, again = load_scan(room["reference"]), load_scan(rescan["reference"])
        r = self.client.changes(reference, again)
        self.assertTrue(r.registered, r.registration.failure_reason)
        ref_ids = sorted(o.id for o in reference.objects)
        self.assertEqual(sorted(o.reference_id for o in r.objects if o.reference_id is not None),
                         ref_ids)
        self.assertEqual(sum(r.counts.values()), len(r.objects))
        moved = {m["instance_reference"] for m in rescan["rigid"]}
        relabelled = {m["id"] for m in rescan["relabelled"]}
        truth = {i: "removed" if i in rescan["removed"] else "moved" if i in moved else
                 "relabelled" if i in relabelled else "unchanged" for i in ref_ids}
        truth.update({i: "added" for i in rescan["added"]})
        right = sum(1 for o in r.objects
                    if truth.get(o.reference_id if o.reference_id is not None else o.rescan_id)
                    == o.change)
        self.assertGreaterEqual(right, 0.8 * len(r.objects))
        for o in r.objects:
            if o.change == "moved":
                self.assertEqual(o.motion.shape, (4, 4))
        with self.assertRaises(SgalignError) as bad:
            self.client.changes(reference, again, moved_min_agreement=2.0)
        self.assertEqual(bad.exception.code, grpc.StatusCode.INVALID_ARGUMENT)

    def test_mosaic_reports_progress_and_a_pose_per_scan(self):
        scan = self.pair["src"].rsplit("_", 1)[0]
        batch = [self.refs[self.pair["src"]], self.refs[self.pair["ref"]]]
        seen = []
        m = self.client.mosaic(batch, progress=seen.append, timeout_s=300)
        self.assertEqual(m.poses.shape, (2, 4, 4))
        self.assertTrue(m.placed.all())
        np.testing.assert_allclose(m.poses[0], np.eye(4), atol=1e-6)  # the origin scan
        self.assertEqual(seen[-1].state, "SUCCEEDED")
        self.assertEqual((seen[-1].done, seen[-1].total), (1, 1))
        self.assertEqual(len(m.edges), 1, scan)

    def test_a_bad_scene_is_invalid_argument_and_the_server_goes_on(self):
        points = np.array([[0, 0, 0], [np.nan, 0, 0], [1, 1, 1]], dtype=np.float32)
        bad = scene_from_arrays(points, np.array([1, 1, 2]), labels="chair")
        with self.assertRaises(SgalignError) as raised:
            self.client.upload(bad)
        self.assertEqual(raised.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        with self.assertRaises(SgalignError) as missing:
            self.client.get_job("job-does-not-exist")
        self.assertEqual(missing.exception.code, grpc.StatusCode.NOT_FOUND)
        self.assertTrue(self.client.overlap(self.refs[self.pair["src"]],
                                            self.refs[self.pair["ref"]]).overlapping)

    def test_scene_json_round_trip_and_optional_fields(self):
        scene = self.scenes[self.pair["src"]]
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "upload.json")
            write_scene_json(scene, path)
            self.assertEqual(read_scene_json(path), scene)
        # The stubs keep proto3 `optional` presence (Debian's protoc; see docs/service.md).
        self.assertFalse(sgalign_pb2.AlignOptions().HasField("top_k"))
        self.assertTrue(sgalign_pb2.AlignOptions(top_k=0).HasField("top_k"))


if __name__ == "__main__":
    unittest.main(verbosity=2)
