"""Scheduler addresses: checked before any work (form, port range), a connection timeout,
and something that is not a Dask scheduler refused before Dask reads its bytes (an HTTP
answer read as a frame length would be a 3 EiB allocation). Only loopback addresses."""

import socket
import threading

import pytest

from lspump.campaign.engine import backend, probe_scheduler, scheduler_address
from lspump.errors import LspumpError, LspumpTypeError


@pytest.mark.parametrize(
    "address,needle",
    [
        ("junk!!", "no port"),
        ("", "empty address"),
        ("   ", "empty address"),
        ("127.0.0.1", "no port"),
        (":8786", "no host"),
        ("127.0.0.1:", "the port '' is not a whole number"),
        ("127.0.0.1:0", "the port 0 is outside 1..65535"),
        ("127.0.0.1:65536", "the port 65536 is outside 1..65535"),
        ("127.0.0.1:99999", "the port 99999 is outside 1..65535"),
        ("127.0.0.1:-1", "the port '-1' is not a whole number"),
        ("127.0.0.1:87x6", "the port '87x6' is not a whole number"),
        ("http://127.0.0.1:8786", "the protocol 'http' is not supported"),
        ("tls://127.0.0.1:8786", "the protocol 'tls' is not supported"),
        ("tcp://127.0.0.1:8786/status", "a path or query after the port"),
        ("::1:8786", "an IPv6 host must be in brackets"),
        ("bad_host!:8786", "is not a host name or IP address"),
        ("300.1.1.1:8786", "is not an IPv4 address"),
    ],
)
def test_malformed_address_refused_without_network(address, needle):
    with pytest.raises(LspumpError, match="expected tcp://HOST:PORT or HOST:PORT") as e:
        scheduler_address(address)
    assert needle in str(e.value)
    assert e.value.argument == "scheduler" and e.value.value == address
    with pytest.raises(LspumpError, match="expected tcp://HOST:PORT"):
        backend("dask", scheduler=address)  # before any cluster or import of Dask


@pytest.mark.parametrize(
    "address,normal",
    [
        ("127.0.0.1:8786", "tcp://127.0.0.1:8786"),
        ("tcp://127.0.0.1:8786", "tcp://127.0.0.1:8786"),
        (" TCP://localhost:1 ", "tcp://localhost:1"),
        ("[::1]:65535", "tcp://[::1]:65535"),
        ("node-3.cluster.example:8786", "tcp://node-3.cluster.example:8786"),
    ],
)
def test_good_address_forms(address, normal):
    assert scheduler_address(address)[0] == normal


def test_address_of_wrong_type():
    with pytest.raises(LspumpTypeError, match="scheduler must be an address text"):
        scheduler_address(8786)


@pytest.mark.parametrize("timeout", [0, -1, float("nan"), 601, "5"])
def test_connect_timeout_checked(timeout):
    with pytest.raises(LspumpError, match="connect_timeout"):
        backend("dask", scheduler="127.0.0.1:8786", connect_timeout=timeout)


def _unused_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_unused_port_on_loopback_refused_at_once():
    port = _unused_port()
    with pytest.raises(
        LspumpError,
        match=rf"127\.0\.0\.1:{port}: cannot reach a Dask scheduler: cannot connect \(Connection refused\)",
    ):
        probe_scheduler(f"127.0.0.1:{port}", 3.0)


@pytest.fixture
def server():
    """A loopback TCP server answering every connection with ``reply`` (None: silent)."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen()
    stop = threading.Event()
    state = {"reply": None}

    def serve():
        srv.settimeout(0.2)
        conns = []
        while not stop.is_set():
            try:
                c, _ = srv.accept()
            except (TimeoutError, socket.timeout, OSError):
                continue
            conns.append(c)
            if state["reply"] is not None:
                c.sendall(state["reply"])
        for c in conns:
            c.close()

    t = threading.Thread(target=serve, daemon=True)
    t.start()
    yield srv.getsockname()[1], state
    stop.set()
    t.join(5)
    srv.close()


def test_http_server_is_not_a_scheduler(server):
    port, state = server
    state["reply"] = b"HTTP/1.1 400 Bad Request\r\n\r\n"
    with pytest.raises(LspumpError, match=r"not a Dask scheduler \(it answered b'HTTP/1.1'"):
        probe_scheduler(f"tcp://127.0.0.1:{port}", 3.0)


def test_silent_server_times_out(server):
    port, _ = server
    with pytest.raises(LspumpError, match="did not greet as a Dask scheduler within 0.5 s"):
        probe_scheduler(f"127.0.0.1:{port}", 0.5)


def test_cli_bad_scheduler_exit_2_nothing_written(tmp_path, cli, cli_error, server):
    spec = tmp_path / "c.toml"
    spec.write_text(
        '[campaign]\nparams = "thesis"\nsampler = "lhs"\nn = 4\nlevels = ["eig"]\n'
        "[vary]\nK_AG = { low = 1, high = 30 }\n"
    )
    cli_error(
        cli("campaign", "run", "c.toml", "--store", "st", "--scheduler", "junk!!"),
        "--scheduler 'junk!!': no port",
        tmp_path,
        ["c.toml"],
    )
    port = _unused_port()
    cli_error(
        cli("campaign", "run", "c.toml", "--store", "st", "--scheduler", f"127.0.0.1:{port}"),
        "Connection refused",
        tmp_path,
        ["c.toml"],
    )
    port, state = server
    state["reply"] = b"HTTP/1.1 400 Bad Request\r\n\r\n"
    cli_error(
        cli(
            "campaign",
            "run",
            "c.toml",
            "--store",
            "st",
            "--scheduler",
            f"127.0.0.1:{port}",
            "--connect-timeout",
            "2",
        ),
        "not a Dask scheduler",
        tmp_path,
        ["c.toml"],
    )
    cli_error(
        cli(
            "campaign",
            "run",
            "c.toml",
            "--store",
            "st",
            "--scheduler",
            "127.0.0.1:1",
            "--connect-timeout",
            "0",
        ),
        "--connect-timeout must be",
        tmp_path,
        ["c.toml"],
    )
    cli_error(
        cli("sweep", "--vary", "K_AG=1:5:3", "--scheduler", "tcp://127.0.0.1:70000"),
        "--scheduler 'tcp://127.0.0.1:70000': the port 70000 is outside 1..65535",
        tmp_path,
        ["c.toml"],
    )
