"""TLS for sweeps on a dask cluster: ``tls://`` addresses with certificates.

A dask scheduler started without TLS accepts any client that reaches its port, and a client
can run arbitrary code on the workers. With TLS (``dask scheduler --protocol tls
--tls-ca-file ca.pem --tls-cert scheduler.pem --tls-key scheduler.key``) every connection is
encrypted and both sides must present a certificate signed by the cluster's CA (dask
requires client certificates: ``ssl.CERT_REQUIRED``), so a client without one is refused.

:func:`scheduler_security` turns the ``rotorlab sweep`` options (``--tls-ca-file``,
``--tls-cert``, ``--tls-key``) or, without them, the dask configuration
(``distributed.comm.tls.ca-file``, ``distributed.comm.tls.client.cert`` / ``.key``, e.g.
from ``DASK_DISTRIBUTED__COMM__TLS__CA_FILE`` or a YAML file in ``~/.config/dask/``) into a
:class:`distributed.security.Security` for :func:`rotorlab.sweep.engine.connect_scheduler`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rotorlab.core.errors import ParameterError, message

#: The ``rotorlab sweep`` options, by Security argument.
OPTIONS = {"tls_ca_file": "--tls-ca-file", "tls_client_cert": "--tls-cert",
           "tls_client_key": "--tls-key"}


def _protocol(address: str) -> str | None:
    return address.split("://", 1)[0] if "://" in address else None


def _check_file(path: str | Path, option: str) -> str:
    p = Path(path).expanduser()
    if not p.is_file():
        raise ParameterError(message(
            f"The {option} file", "an existing PEM file", repr(str(path)),
            "give the path of the file (certificates for dask TLS are PEM files; see "
            "`rotorlab sweep --help`)."))
    try:
        text = p.read_text(encoding="ascii", errors="strict")
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(message(f"The {option} file", "a readable PEM text file",
                                     f"{path} ({type(exc).__name__})",
                                     "give the PEM file, not a DER/binary one.")) from None
    if "-----BEGIN " not in text:
        raise ParameterError(message(f"The {option} file", "a PEM file (-----BEGIN ...-----)",
                                     str(path), "give the PEM-encoded certificate or key."))
    return str(p)


def scheduler_security(address: str | None, *, ca_file: str | Path | None = None,
                       cert: str | Path | None = None, key: str | Path | None = None
                       ) -> tuple[str | None, Any]:
    """The address to connect to and the :class:`distributed.security.Security` to use.

    Parameters
    ----------
    address : str or None
        The scheduler address (``tls://HOST:PORT``, ``tcp://HOST:PORT`` or ``HOST:PORT``;
        ``None`` or ``"local"``: local processes).
    ca_file : path, optional
        PEM file of the CA that signed the scheduler's and the client's certificates.
    cert : path, optional
        PEM file of the client certificate (may also hold the key).
    key : path, optional
        PEM file of the client's private key (if not in ``cert``).

    Returns
    -------
    (address, security)
        With certificate files, a bare ``HOST:PORT`` becomes ``tls://HOST:PORT`` and
        ``security`` requires encryption. A ``tls://`` address without files takes the
        certificates from the dask configuration. Otherwise ``security`` is None.

    Raises
    ------
    ParameterError
        Files given without a scheduler or with a ``tcp://`` address, a missing or non-PEM
        file, a client certificate without the CA (or the reverse), or a ``tls://`` address
        with no certificates configured.
    """
    given = {k: v for k, v in zip(OPTIONS, (ca_file, cert, key), strict=True) if v is not None}
    if given and (address is None or address == "local"):
        raise ParameterError(message(
            "The TLS options " + ", ".join(OPTIONS[k] for k in given), "used with a dask "
            "scheduler", "no --scheduler (local processes)",
            "add --scheduler tls://HOST:PORT, or leave the TLS options out."))
    if address is None or address == "local":
        return address, None
    proto = _protocol(address)
    if not given:
        if proto != "tls":
            return address, None
        from distributed.security import Security

        sec = Security()  # distributed.comm.tls.* from the dask configuration
        if not sec.tls_ca_file or not sec.tls_client_cert:
            raise ParameterError(message(
                f"The tls:// scheduler {address}", "used with the cluster's CA and a client "
                "certificate",
                "none given and none in the dask configuration (distributed.comm.tls)",
                "give --tls-ca-file ca.pem --tls-cert client.pem --tls-key client.key, or set "
                "DASK_DISTRIBUTED__COMM__TLS__CA_FILE, ..._CLIENT__CERT and ..._CLIENT__KEY."))
        return address, sec
    if proto not in (None, "tls"):
        raise ParameterError(message(
            "The scheduler address with TLS certificates", "a tls://HOST:PORT address",
            address, f"write --scheduler tls://{address.split('://', 1)[1]} (a {proto}:// "
            "connection is not encrypted)."))
    if "tls_ca_file" not in given or "tls_client_cert" not in given:
        missing = [OPTIONS[k] for k in ("tls_ca_file", "tls_client_cert") if k not in given]
        raise ParameterError(message(
            "The TLS options", "--tls-ca-file (to check the scheduler) and --tls-cert (the "
            "scheduler refuses clients without a certificate)", "missing " + ", ".join(missing),
            "give both (and --tls-key unless the key is in the --tls-cert file)."))
    files = {k: _check_file(v, OPTIONS[k]) for k, v in given.items()}
    from distributed.security import Security

    sec = Security(require_encryption=True, **files)
    return (address if proto == "tls" else f"tls://{address}"), sec


__all__ = ["OPTIONS", "scheduler_security"]
