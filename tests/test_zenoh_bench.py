"""`bench_fabric`: liveliness detection after SIGKILL, call round trips and throughput on loopback."""

import pytest

pytest.importorskip("zenoh")

from schemas import assert_matches  # noqa: E402

from peisplan.fabrics.zenoh.bench import bench_fabric  # noqa: E402


def test_bench_fabric_measures_detection_round_trip_and_throughput():
    r = bench_fabric(repeat=2, calls=200, messages=2000, lease_ms=400)
    kill = r["detection_ms"]["sigkill"]
    assert kill["n"] == 2 and 0 < kill["min"] <= kill["median"] <= kill["max"] < 1000  # the TCP link closes
    assert 300 < r["detection_ms"]["sigstop_once"] < 5000  # only the lease tells
    trip = r["round_trip_us"]
    assert trip["n"] == 200 and 0 < trip["min"] <= trip["median"] <= trip["p99"] <= trip["max"]
    assert trip["payload_bytes"] == 64
    for kind in ("fabric", "zenoh"):
        assert r["throughput_msgs_per_s"][kind]["median"] > 1000
    assert_matches(r, "bench-fabric.json")
