"""The TLS options of ``rotorlab sweep`` checked before any connection (issue 17).

Reference: the rules of :func:`rotorlab.sweep.security.scheduler_security` (certificates only
with a ``tls://`` scheduler, both the CA and a client certificate, PEM files), each broken
once; the CLI turns each into one ``error:`` line with exit code 2 and writes nothing.
"""

import pytest
from typer.testing import CliRunner

from rotorlab.core.errors import ParameterError
from rotorlab.sweep.security import scheduler_security

pytest.importorskip("distributed")

PEM = "-----BEGIN CERTIFICATE-----\nMIIB\n-----END CERTIFICATE-----\n"


@pytest.fixture
def pem(tmp_path):
    p = tmp_path / "x.pem"
    p.write_text(PEM)
    return p


def test_no_tls_is_unchanged():
    assert scheduler_security(None) == (None, None)
    assert scheduler_security("local") == ("local", None)
    assert scheduler_security("tcp://127.0.0.1:8786") == ("tcp://127.0.0.1:8786", None)


def test_certificates_make_a_bare_address_tls(pem):
    address, sec = scheduler_security("127.0.0.1:8786", ca_file=pem, cert=pem)
    assert address == "tls://127.0.0.1:8786"
    assert sec.require_encryption and sec.tls_ca_file == str(pem)
    assert sec.tls_client_cert == str(pem)


@pytest.mark.parametrize("address, kw, words", [
    ("tcp://127.0.0.1:8786", {"ca_file": "P", "cert": "P"}, "tls://127.0.0.1:8786"),
    (None, {"ca_file": "P"}, "--tls-ca-file"),
    ("tls://127.0.0.1:8786", {"ca_file": "P"}, "missing --tls-cert"),
    ("tls://127.0.0.1:8786", {"ca_file": "P", "cert": "nofile.pem"}, "--tls-cert file"),
    ("tls://127.0.0.1:8786", {"ca_file": "NOTPEM", "cert": "P"}, "PEM"),
])
def test_bad_tls_options_are_one_error(tmp_path, pem, address, kw, words):
    (tmp_path / "bad.txt").write_text("not a certificate")
    files = {"P": str(pem), "NOTPEM": str(tmp_path / "bad.txt")}
    kw = {k: files.get(v, str(tmp_path / v)) for k, v in kw.items()}
    with pytest.raises(ParameterError, match="Fix:") as err:
        scheduler_security(address, **kw)
    assert words in str(err.value)


def test_tls_address_without_certificates_says_how(monkeypatch):
    import dask

    with dask.config.set({"distributed.comm.tls.ca-file": None,
                          "distributed.comm.tls.client.cert": None}), \
            pytest.raises(ParameterError, match="--tls-ca-file"):
        scheduler_security("tls://127.0.0.1:8786")


def test_tls_certificates_from_the_dask_configuration(pem):
    import dask

    with dask.config.set({"distributed.comm.tls.ca-file": str(pem),
                          "distributed.comm.tls.client.cert": str(pem)}):
        address, sec = scheduler_security("tls://127.0.0.1:8786")
    assert address == "tls://127.0.0.1:8786" and sec.tls_ca_file == str(pem)


def test_cli_refuses_tls_files_with_a_tcp_address(tmp_path, pem):
    from rotorlab.cli.main import app

    cfg = tmp_path / "sq.toml"
    cfg.write_text('[sweep]\nanalysis = "demo.sleep"\n[base.demo]\nx = 0.0\n'
                   '[sweep.grid]\n"demo.x" = [2.0]\n')
    res = CliRunner().invoke(app, ["sweep", str(cfg), "--out", str(tmp_path / "o"),
                                   "--scheduler", "tcp://127.0.0.1:9", "--tls-ca-file", str(pem),
                                   "--tls-cert", str(pem)])
    assert res.exit_code == 2 and res.output.count("error:") == 1
    assert "tls://127.0.0.1:9" in res.output and not (tmp_path / "o").exists()
