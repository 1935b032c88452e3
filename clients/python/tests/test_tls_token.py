"""TLS (CA file) and bearer tokens. Tokens against a stand-in ModelService
in this process (the toonstyle services do not check tokens yet), to show
what the client sends; TLS also against the real services started with
--tls_cert/--tls_key."""

import subprocess
from concurrent import futures

import grpc
import pytest

import toonstyle
from conftest import Cluster
from toonstyle.v1 import model_pb2, model_pb2_grpc


class TokenCheckingModel(model_pb2_grpc.ModelServiceServicer):
    def __init__(self):
        self.seen = []

    def ListModels(self, request, context):
        metadata = dict(context.invocation_metadata())
        self.seen.append(metadata.get("authorization"))
        if metadata.get("authorization") != "Bearer s3cret":
            context.abort(grpc.StatusCode.UNAUTHENTICATED, "missing or unknown token")
        return model_pb2.ListModelsResponse(models=[model_pb2.ModelInfo(name="m")])


@pytest.fixture(scope="module")
def certificate(tmp_path_factory):
    d = tmp_path_factory.mktemp("tls")
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
                    "-subj", "/CN=localhost", "-addext", "subjectAltName=DNS:localhost",
                    "-keyout", str(d / "key.pem"), "-out", str(d / "cert.pem")],
                   check=True, capture_output=True)
    return d / "cert.pem", d / "key.pem"


def serve(servicer, credentials=None):
    server = grpc.server(futures.ThreadPoolExecutor(max_workers=2))
    model_pb2_grpc.add_ModelServiceServicer_to_server(servicer, server)
    if credentials is None:
        port = server.add_insecure_port("127.0.0.1:0")
    else:
        port = server.add_secure_port("127.0.0.1:0", credentials)
    server.start()
    return server, f"127.0.0.1:{port}"


def test_bearer_token_is_sent_and_unauthenticated_is_mapped(tmp_path):
    servicer = TokenCheckingModel()
    server, address = serve(servicer)
    try:
        with toonstyle.Client(model=address, token="s3cret") as c:
            assert [m.name for m in c.list_models()] == ["m"]
        token_file = tmp_path / "token"
        token_file.write_text("s3cret\n")
        with toonstyle.Client(model=address, token_file=str(token_file)) as c:
            assert [m.name for m in c.list_models()] == ["m"]
        with toonstyle.Client(model=address) as c:
            with pytest.raises(toonstyle.Unauthenticated, match="missing or unknown token"):
                c.list_models()
        assert servicer.seen == ["Bearer s3cret", "Bearer s3cret", None]
    finally:
        server.stop(0)


def test_tls_with_a_ca_file(certificate):
    cert, key = certificate
    credentials = grpc.ssl_server_credentials([(key.read_bytes(), cert.read_bytes())])
    servicer = TokenCheckingModel()
    server, address = serve(servicer, credentials)
    try:
        with toonstyle.Client(model=address, ca_file=str(cert), server_name="localhost",
                              token="s3cret", timeout=5) as c:
            assert [m.name for m in c.list_models()] == ["m"]
        # Without the CA (plain text to a TLS port) the call cannot succeed.
        with toonstyle.Client(model=address, timeout=2) as c:
            with pytest.raises(toonstyle.ServiceError) as info:
                c.list_models()
            assert info.value.code == grpc.StatusCode.UNAVAILABLE
    finally:
        server.stop(0)


def test_option_mistakes_are_refused_before_connecting(tmp_path):
    with pytest.raises(ValueError, match="not both"):
        toonstyle.Client(token="a", token_file="b")
    with pytest.raises(ValueError, match="need ca_file"):
        toonstyle.Client(server_name="x")
    empty = tmp_path / "empty"
    empty.write_text("\n")
    with pytest.raises(ValueError, match="empty token"):
        toonstyle.Client(token_file=str(empty))


def test_tls_against_the_real_services(tmp_path):
    d = tmp_path
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
                    "-subj", "/CN=localhost",
                    "-addext", "subjectAltName=IP:127.0.0.1,DNS:localhost",
                    "-keyout", str(d / "key.pem"), "-out", str(d / "cert.pem")],
                   check=True, capture_output=True)
    cluster = Cluster(str(d / "cluster"),
                      flags=[f"--tls_cert={d / 'cert.pem'}", f"--tls_key={d / 'key.pem'}"],
                      client_kwargs={"ca_file": str(d / "cert.pem"), "timeout": 5})
    cluster.start()
    try:
        with cluster.client() as c:
            assert c.health("renderer") == "SERVING"
            assert c.list_models() == []
        with toonstyle.Client(cluster.addresses["extractor"], cluster.addresses["model"],
                              cluster.addresses["renderer"], timeout=2) as c:
            with pytest.raises(toonstyle.ServiceError) as info:
                c.list_models()
            assert info.value.code == grpc.StatusCode.UNAVAILABLE
    finally:
        codes = cluster.stop()
    assert all(code == 0 for code in codes.values()), f"services exited with {codes}"
