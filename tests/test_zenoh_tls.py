"""Zenoh over TLS with mutual authentication, on loopback (docs/zenoh.md, *Trust model*): a throwaway
CA and certificates made here; fabric round trips between two sessions that hold certificates of
the CA; a session without the CA, with another CA, without a client certificate, or over plain TCP
cannot join; access control by certificate name; a whole distributed run (`--spawn --listen
tls/127.0.0.1:0 --zenoh-config FILE`) runs over TLS only and gives the in-process events."""

import datetime
import ipaddress
import json
import os
import subprocess
import sys
import time

import pytest

pytest.importorskip("zenoh")
pytest.importorskip("cryptography")

from cryptography import x509  # noqa: E402
from cryptography.hazmat.primitives import hashes, serialization  # noqa: E402
from cryptography.hazmat.primitives.asymmetric import ec  # noqa: E402
from cryptography.x509.oid import NameOID  # noqa: E402

from peisplan.execute.run import execute  # noqa: E402
from peisplan.execute.scenario import load_execution  # noqa: E402
from peisplan.fabrics.base import NoReply  # noqa: E402
from peisplan.fabrics.zenoh.fabric import ZenohFabric  # noqa: E402
from peisplan.trace import read_trace  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXP1 = os.path.join(ROOT, "scenarios", "exp1-cross-door.toml")
NOW = datetime.datetime.now(datetime.UTC)


def _name(cn):
    return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, cn)])


def _certificate(subject, key, issuer, issuer_key, *, ca):
    builder = (
        x509.CertificateBuilder()
        .subject_name(_name(subject))
        .issuer_name(_name(issuer))
        .public_key(key.public_key())
        .serial_number(x509.random_serial_number())
        .not_valid_before(NOW - datetime.timedelta(minutes=5))
        .not_valid_after(NOW + datetime.timedelta(days=1))
        .add_extension(x509.BasicConstraints(ca=ca, path_length=None), critical=True)
    )
    if not ca:  # the machine's names: what a peer connecting to tls/127.0.0.1:PORT verifies
        builder = builder.add_extension(
            x509.SubjectAlternativeName([x509.DNSName("localhost"), x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]),
            critical=False,
        )
    return builder.sign(issuer_key, hashes.SHA256())


def _authority(directory, name):
    """A CA ``name`` and one machine certificate it signed: ``NAME-ca.pem``, ``NAME.pem``, ``NAME.key``."""
    ca_key, key = ec.generate_private_key(ec.SECP256R1()), ec.generate_private_key(ec.SECP256R1())
    ca = _certificate(f"{name} CA", ca_key, f"{name} CA", ca_key, ca=True)
    cert = _certificate(f"{name} machine", key, f"{name} CA", ca_key, ca=False)
    files = {"ca": directory / f"{name}-ca.pem", "cert": directory / f"{name}.pem", "key": directory / f"{name}.key"}
    files["ca"].write_bytes(ca.public_bytes(serialization.Encoding.PEM))
    files["cert"].write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    files["key"].write_bytes(
        key.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8, serialization.NoEncryption())
    )
    return {k: str(v) for k, v in files.items()}


def _config(path, *, only_tls=False, access_control=None, **tls):
    link = {"tls": tls, **({"protocols": ["tls"]} if only_tls else {})}
    config = {"transport": {"link": link}, **({"access_control": access_control} if access_control else {})}
    path.write_text("// a Zenoh configuration (JSON5)\n" + json.dumps(config, indent=2))
    return str(path)


def _not_the_world(common_name):
    """docs/zenoh.md's access-control example: the holder of ``common_name`` may not pose as the world server."""
    return {
        "enabled": True,
        "default_permission": "allow",
        "rules": [
            {
                "id": "not-the-world",
                "permission": "deny",
                "flows": ["ingress"],
                "messages": ["declare_queryable", "reply", "put"],
                "key_exprs": ["world/**"],
            }
        ],
        "subjects": [{"id": "machine-b", "cert_common_names": [common_name]}],
        "policies": [{"rules": ["not-the-world"], "subjects": ["machine-b"]}],
    }


@pytest.fixture(scope="module")
def pki(tmp_path_factory):
    d = tmp_path_factory.mktemp("pki")
    lab, other = _authority(d, "lab"), _authority(d, "other")
    mtls = {
        "enable_mtls": True,
        "root_ca_certificate": lab["ca"],
        "listen_certificate": lab["cert"],
        "listen_private_key": lab["key"],
        "connect_certificate": lab["cert"],
        "connect_private_key": lab["key"],
    }
    return {
        "lab": _config(d / "lab.json5", only_tls=True, **mtls),
        "lab-acl": _config(d / "lab-acl.json5", only_tls=True, access_control=_not_the_world("lab machine"), **mtls),
        # who must not get in: its own certificate but not the lab's CA, another CA, no certificate
        "no-ca": _config(d / "no-ca.json5", connect_certificate=other["cert"], connect_private_key=other["key"]),
        "other-ca": _config(
            d / "other-ca.json5",
            root_ca_certificate=other["ca"],
            connect_certificate=other["cert"],
            connect_private_key=other["key"],
        ),
        "no-cert": _config(d / "no-cert.json5", root_ca_certificate=lab["ca"]),
    }


def _reaches(fabric, key, seconds):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            return fabric.call(key, "ping", timeout=0.5)
        except NoReply:
            time.sleep(0.05)
    return None


def test_fabric_round_trips_over_mutual_tls_and_who_cannot_join(pki):
    import threading

    a = ZenohFabric(listen="tls/127.0.0.1:0", config=pki["lab"], timeout=5.0)
    (endpoint,) = a.endpoints()
    assert endpoint.startswith("tls/127.0.0.1:") and not endpoint.endswith(":0")
    a.serve("kernel/a/cmd", lambda request: {"echo": request})
    a.declare_queryable("peis/a/**", lambda expr: [("peis/a/laser/id1/info", {"id": "id1"})])
    a.declare_token("peis/a/laser/id1")
    stop = threading.Event()
    server = threading.Thread(target=lambda: [a.dispatch(0.02) for _ in iter(stop.is_set, True)], daemon=True)
    server.start()
    try:
        b = ZenohFabric(listen="tls/127.0.0.1:0", connect=[endpoint], config=pki["lab"], timeout=5.0)
        try:
            assert _reaches(b, "kernel/a/cmd", 10.0) == {"echo": "ping"}
            assert b.query("peis/*/*/*/info") == [("peis/a/laser/id1/info", {"id": "id1"})]
            assert b.present("peis/a/*/*") == ["peis/a/laser/id1"]
        finally:
            b.close()
        for name in ("no-ca", "other-ca", "no-cert"):
            intruder = ZenohFabric(connect=[endpoint], config=pki[name], timeout=2.0)
            try:
                assert _reaches(intruder, "kernel/a/cmd", 1.5) is None, name
                assert intruder.present("peis/**") == [], name
            finally:
                intruder.close()
        plain = ZenohFabric(connect=[endpoint.replace("tls/", "tcp/")], timeout=2.0)
        try:
            assert _reaches(plain, "kernel/a/cmd", 1.5) is None
        finally:
            plain.close()
    finally:
        stop.set()
        server.join()
        a.close()


def test_access_control_by_certificate_keeps_a_peer_from_posing_as_the_world_server(pki):
    import threading

    a = ZenohFabric(listen="tls/127.0.0.1:0", config=pki["lab-acl"], timeout=5.0)
    b = ZenohFabric(listen="tls/127.0.0.1:0", connect=a.endpoints(), config=pki["lab"], timeout=5.0)
    b.serve("kernel/b/cmd", lambda request: "kernel")
    b.serve("world/call", lambda request: "a fake world")
    stop = threading.Event()
    server = threading.Thread(target=lambda: [b.dispatch(0.02) for _ in iter(stop.is_set, True)], daemon=True)
    server.start()
    try:
        assert _reaches(a, "kernel/b/cmd", 10.0) == "kernel"
        assert _reaches(a, "world/call", 1.5) is None
    finally:
        stop.set()
        server.join()
        b.close()
        a.close()


def test_a_distributed_run_over_tls_only_on_the_command_line(pki, tmp_path):
    trace = tmp_path / "tls.mcap"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "peisplan.cli",
            "execute",
            EXP1,
            "--fabric",
            "zenoh",
            "--spawn",
            "--listen",
            "tls/127.0.0.1:0",
            "--zenoh-config",
            pki["lab"],
            "--json",
            "--trace",
            str(trace),
        ],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["outcome"] == "success"
    local = execute(load_execution(EXP1))
    events = [{"t": e.t, "type": e.type, **e.fields} for e in read_trace(str(trace)).events]
    assert events == local["events"]
