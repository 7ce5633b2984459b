"""Sweeps on a dask cluster secured with TLS, on loopback (issue 17).

A throwaway CA and certificates are made with ``openssl`` in the test; the scheduler and its
worker run with ``--protocol tls`` and require client certificates (dask sets
``ssl.CERT_REQUIRED``). References: the analytic ``x**2`` of ``demo.sleep`` for the values a
TLS sweep returns; refusal of a client without a certificate, with a certificate from another
CA, and of a plain ``tcp://`` client, each within the connection timeout.
"""

import os
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest
from typer.testing import CliRunner

from rotorlab.core.errors import ParameterError
from rotorlab.sweep.engine import connect_scheduler, run_sweep
from rotorlab.sweep.grid import Grid
from rotorlab.sweep.security import scheduler_security

pytestmark = pytest.mark.cluster
distributed = pytest.importorskip("distributed")

sys.path.insert(0, os.path.dirname(__file__))
from test_dask_cluster import _dask_exe, _free_port, _stop  # noqa: E402


def _openssl(*args, cwd):
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True, timeout=60)


def _make_ca(d, name):
    _openssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "2", "-subj",
             f"/CN={name}", "-keyout", f"{name}.key", "-out", f"{name}.pem", cwd=d)


def _make_cert(d, ca, name):
    """A certificate for ``name`` signed by ``ca`` (SAN IP 127.0.0.1)."""
    _openssl("req", "-newkey", "rsa:2048", "-nodes", "-subj", f"/CN={name}", "-keyout",
             f"{name}.key", "-out", f"{name}.csr", cwd=d)
    (d / f"{name}.ext").write_text("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
    _openssl("x509", "-req", "-in", f"{name}.csr", "-CA", f"{ca}.pem", "-CAkey", f"{ca}.key",
             "-CAcreateserial", "-days", "2", "-extfile", f"{name}.ext", "-out", f"{name}.pem",
             cwd=d)
    return d / f"{name}.pem", d / f"{name}.key"


@pytest.fixture(scope="module")
def certs(tmp_path_factory):
    if shutil.which("openssl") is None:
        pytest.skip("openssl is not installed")
    d = tmp_path_factory.mktemp("tls")
    _make_ca(d, "ca")
    _make_ca(d, "rogue_ca")
    out = {"ca": d / "ca.pem", "rogue_ca": d / "rogue_ca.pem"}
    for name in ("scheduler", "worker", "client"):
        out[name] = _make_cert(d, "ca", name)
    out["rogue_client"] = _make_cert(d, "rogue_ca", "rogue_client")
    return out


@pytest.fixture(scope="module")
def tls_cluster(certs, tmp_path_factory):
    """A ``tls://127.0.0.1:PORT`` scheduler requiring certificates, with one worker."""
    logs = tmp_path_factory.mktemp("dask-tls-logs")
    port = _free_port()
    address = f"tls://127.0.0.1:{port}"
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    env.pop("DASK_SCHEDULER_ADDRESS", None)
    dask = _dask_exe()
    ca = str(certs["ca"])
    procs = []
    try:
        s_cert, s_key = certs["scheduler"]
        procs.append(subprocess.Popen(
            [*dask, "scheduler", "--protocol", "tls", "--host", "127.0.0.1", "--port",
             str(port), "--no-dashboard", "--tls-ca-file", ca, "--tls-cert", str(s_cert),
             "--tls-key", str(s_key)],
            stdout=subprocess.DEVNULL, stderr=open(logs / "scheduler.log", "w"),  # noqa: SIM115
            env=env, start_new_session=True, cwd=logs))
        w_cert, w_key = certs["worker"]
        procs.append(subprocess.Popen(
            [*dask, "worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard",
             "--host", "127.0.0.1", "--death-timeout", "60", "--tls-ca-file", ca, "--tls-cert",
             str(w_cert), "--tls-key", str(w_key)],
            stdout=subprocess.DEVNULL, stderr=open(logs / "worker.log", "w"),  # noqa: SIM115
            env=env, start_new_session=True, cwd=logs))
        _, sec = scheduler_security(address, ca_file=ca, cert=certs["client"][0],
                                    key=certs["client"][1])
        t0 = time.monotonic()
        while True:  # the scheduler takes a moment to listen
            try:
                client = connect_scheduler(address, timeout=5.0, security=sec)
                break
            except ParameterError:
                if time.monotonic() - t0 > 60:
                    raise
                time.sleep(0.5)
        try:
            client.wait_for_workers(1, timeout=90)
        finally:
            client.close()
        yield address
    finally:
        for p in reversed(procs):
            _stop(p)


def test_tls_sweep_with_certificates(tls_cluster, certs, tmp_path):
    """Reference: demo.sleep returns x**2; every point is computed on the TLS cluster."""
    address, sec = scheduler_security(tls_cluster, ca_file=certs["ca"],
                                      cert=certs["client"][0], key=certs["client"][1])
    res = run_sweep("demo.sleep", Grid({"demo.x": [1.0, 2.0, 3.0]}), tmp_path / "s",
                    base={"demo": {"x": 0.0}}, scheduler=address, security=sec,
                    progress=False)
    assert res.data.attrs["run_backend"] == "dask"
    assert res.data.attrs["run_scheduler"].startswith("tls://")
    np.testing.assert_allclose(res.data["x_squared"].values, [1.0, 4.0, 9.0], rtol=0, atol=0)


@pytest.mark.parametrize("who", ["no certificate", "another CA's certificate", "plain tcp"])
def test_scheduler_refuses_clients_without_its_certificate(tls_cluster, certs, who):
    from distributed.security import Security

    address = tls_cluster
    if who == "no certificate":
        sec = Security(tls_ca_file=str(certs["ca"]), require_encryption=True)
    elif who == "another CA's certificate":
        c, k = certs["rogue_client"]
        sec = Security(tls_ca_file=str(certs["ca"]), tls_client_cert=str(c),
                       tls_client_key=str(k), require_encryption=True)
    else:
        sec, address = None, tls_cluster.replace("tls://", "tcp://")
    t0 = time.monotonic()
    with pytest.raises(ParameterError) as err:
        connect_scheduler(address, timeout=2.0, security=sec).close()
    assert time.monotonic() - t0 < 10.0
    assert "127.0.0.1" in str(err.value) and "Fix:" in str(err.value)
    if sec is not None:
        assert "TLS connection" in str(err.value) and "--tls-cert" in str(err.value)


def test_cli_sweep_over_tls(tls_cluster, certs, tmp_path):
    """`rotorlab sweep --scheduler tls://... --tls-ca-file --tls-cert --tls-key` end to end;
    without --tls-cert it is one error line (exit 2) and nothing is written."""
    from rotorlab.cli.main import app

    cfg = tmp_path / "sq.toml"
    cfg.write_text('[sweep]\nanalysis = "demo.sleep"\n[base.demo]\nx = 0.0\n'
                   '[sweep.grid]\n"demo.x" = [2.0, 3.0]\n')
    c, k = certs["client"]
    res = CliRunner().invoke(app, ["sweep", str(cfg), "--out", str(tmp_path / "o"),
                                   "--scheduler", tls_cluster, "--tls-ca-file",
                                   str(certs["ca"]), "--tls-cert", str(c), "--tls-key", str(k),
                                   "--no-progress"])
    assert res.exit_code == 0, res.output
    assert f"written to {tmp_path / 'o'}/:" in res.stdout
    res = CliRunner().invoke(app, ["sweep", str(cfg), "--out", str(tmp_path / "o2"),
                                   "--scheduler", tls_cluster, "--tls-ca-file",
                                   str(certs["ca"]), "--no-progress"])
    assert res.exit_code == 2
    assert res.output.count("error:") == 1 and "--tls-cert" in res.output
    assert not (tmp_path / "o2").exists()
