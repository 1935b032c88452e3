"""Client: one object for the three toonstyle services.

    with toonstyle.Client(model="127.0.0.1:50052", token="...") as c:
        seq = c.import_motion("walk.bvh", character="hero", motion_class="walk")

Every method converts its arguments to the request proto, calls with the
client's deadline (``timeout`` seconds; ``stream_timeout`` for training
watches and renders) and bearer token, and converts the answer back to
numpy arrays or small dataclasses. A failed call raises the
toonstyle.errors class of its status code with the server's message.

Thread safety: a Client may be shared by threads (gRPC channels are);
close() it once, after the last call.
"""

import os
import tempfile

import grpc
import numpy as np

from toonstyle import errors
from toonstyle.jobs import Job, JobFailed, RenderProgress, TrainProgress  # noqa: F401
from toonstyle.sequence import Sequence
from toonstyle.v1 import (common_pb2, extractor_pb2, extractor_pb2_grpc, model_pb2,
                          model_pb2_grpc, renderer_pb2, renderer_pb2_grpc)

DEFAULT_ADDRESSES = {
    "extractor": ("TOONSTYLE_EXTRACTOR", "127.0.0.1:50051"),
    "model": ("TOONSTYLE_MODEL", "127.0.0.1:50052"),
    "renderer": ("TOONSTYLE_RENDERER", "127.0.0.1:50053"),
}

_FORMATS_BY_EXTENSION = {
    ".bvh": extractor_pb2.MOTION_FORMAT_BVH,
    ".json": extractor_pb2.MOTION_FORMAT_SEQUENCE_JSON,
    ".csv": extractor_pb2.MOTION_FORMAT_SEQUENCE_CSV,
    ".yaml": extractor_pb2.MOTION_FORMAT_CHAR_CFG,
    ".yml": extractor_pb2.MOTION_FORMAT_CHAR_CFG,
}
_FORMATS_BY_NAME = {
    "bvh": extractor_pb2.MOTION_FORMAT_BVH,
    "coco": extractor_pb2.MOTION_FORMAT_COCO,
    "openpose": extractor_pb2.MOTION_FORMAT_OPENPOSE,
    "json": extractor_pb2.MOTION_FORMAT_SEQUENCE_JSON,
    "csv": extractor_pb2.MOTION_FORMAT_SEQUENCE_CSV,
    "char_cfg": extractor_pb2.MOTION_FORMAT_CHAR_CFG,
}
_OUTPUTS = {
    "mp4": renderer_pb2.OUTPUT_FORMAT_MP4,
    "gif": renderer_pb2.OUTPUT_FORMAT_GIF,
    "png": renderer_pb2.OUTPUT_FORMAT_PNG_SEQUENCE,
}
_HEALTH = ("UNKNOWN", "SERVING", "NOT_SERVING", "SERVICE_UNKNOWN")


def _read_bytes(path):
    with open(path, "rb") as f:
        return f.read()


def _write_atomically(path, data):
    directory = os.path.dirname(os.path.abspath(path))
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=".toonstyle-")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; a written file should not be
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


class Client:
    """The three services behind one object.

    Addresses default to $TOONSTYLE_EXTRACTOR / $TOONSTYLE_MODEL /
    $TOONSTYLE_RENDERER, then 127.0.0.1:50051-50053.

    ca_file: PEM file of the CA that signed the servers' certificates; set,
      the channels use TLS (client_cert_file + client_key_file add a client
      certificate for mTLS; server_name overrides the name checked).
    token / token_file: a bearer token sent with every call as
      ``authorization: Bearer <token>`` (token_file: its first line).
    timeout: deadline in seconds of a unary call; stream_timeout of a
      training watch or a render (None = no deadline).
    """

    def __init__(self, extractor=None, model=None, renderer=None, *, ca_file=None,
                 client_cert_file=None, client_key_file=None, server_name=None,
                 token=None, token_file=None, timeout=30.0, stream_timeout=600.0,
                 max_message_mb=256):
        if token is not None and token_file is not None:
            raise ValueError("give token or token_file, not both")
        if token_file is not None:
            with open(token_file, encoding="utf-8") as f:
                token = f.readline().strip()
            if not token:
                raise ValueError(f"{token_file}: empty token")
        self._metadata = (("authorization", f"Bearer {token}"),) if token else ()
        self.timeout = timeout
        self.stream_timeout = stream_timeout
        options = [("grpc.max_receive_message_length", max_message_mb << 20),
                   ("grpc.max_send_message_length", max_message_mb << 20)]
        credentials = None
        if ca_file is not None:
            chain = _read_bytes(client_cert_file) if client_cert_file else None
            key = _read_bytes(client_key_file) if client_key_file else None
            if (chain is None) != (key is None):
                raise ValueError("mTLS needs both client_cert_file and client_key_file")
            credentials = grpc.ssl_channel_credentials(
                root_certificates=_read_bytes(ca_file), private_key=key,
                certificate_chain=chain)
            if server_name:
                options.append(("grpc.ssl_target_name_override", server_name))
        elif client_cert_file or client_key_file or server_name:
            raise ValueError("client certificates and server_name need ca_file (TLS)")
        given = {"extractor": extractor, "model": model, "renderer": renderer}
        self.addresses = {}
        self._channels = {}
        for name, (env, default) in DEFAULT_ADDRESSES.items():
            address = given[name] or os.environ.get(env) or default
            self.addresses[name] = address
            if credentials is not None:
                self._channels[name] = grpc.secure_channel(address, credentials, options)
            else:
                self._channels[name] = grpc.insecure_channel(address, options)
        self._extractor = extractor_pb2_grpc.ExtractorStub(self._channels["extractor"])
        self._model = model_pb2_grpc.ModelServiceStub(self._channels["model"])
        self._renderer = renderer_pb2_grpc.RendererStub(self._channels["renderer"])

    # -- plumbing ----------------------------------------------------------

    def close(self):
        for channel in self._channels.values():
            channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _call(self, service, method, request, timeout=None):
        stub = {"extractor": self._extractor, "model": self._model,
                "renderer": self._renderer}[service]
        try:
            return getattr(stub, method)(request, timeout=timeout or self.timeout,
                                         metadata=self._metadata)
        except grpc.RpcError as e:
            raise errors.from_rpc_error(e, service, method) from None

    def _stream(self, service, method, request, timeout):
        stub = {"model": self._model, "renderer": self._renderer}[service]
        timeout = self.stream_timeout if timeout is None else timeout
        try:
            yield from getattr(stub, method)(request, timeout=timeout,
                                             metadata=self._metadata)
        except grpc.RpcError as e:
            raise errors.from_rpc_error(e, service, method) from None

    # -- health --------------------------------------------------------------

    def health(self, service="model", name=""):
        """The standard health check of one service ("extractor", "model" or
        "renderer"): "SERVING", "NOT_SERVING" or "SERVICE_UNKNOWN".
        (grpc.health.v1 messages are one field each, encoded here by hand:
        Debian ships no grpcio-health-checking.)"""
        encoded = name.encode()
        if len(encoded) > 127:
            raise ValueError("health service name longer than 127 bytes")
        request = (b"\x0a" + bytes([len(encoded)]) + encoded) if encoded else b""
        check = self._channels[service].unary_unary("/grpc.health.v1.Health/Check")
        try:
            reply = check(request, timeout=self.timeout, metadata=self._metadata)
        except grpc.RpcError as e:
            raise errors.from_rpc_error(e, service, "Health.Check") from None
        status = reply[1] if len(reply) >= 2 and reply[0] == 0x08 else 0
        return _HEALTH[status] if status < len(_HEALTH) else f"UNKNOWN_{status}"

    # -- extractor -----------------------------------------------------------

    def import_motion(self, source, *, format=None, file_name=None, character="",
                      motion_class="", azimuth=0.0, elevation=0.0, joint_map=None,
                      min_confidence=0.0, fps=0.0):
        """Imports a motion file (a path, or bytes with format/file_name)
        into a Sequence. format: "bvh", "coco", "openpose", "json", "csv",
        "char_cfg"; None = from the file name's extension."""
        if isinstance(source, (bytes, bytearray)):
            content = bytes(source)
        else:
            content = _read_bytes(source)
            file_name = file_name or os.path.basename(os.fspath(source))
        file_name = file_name or ""
        if format is None:
            ext = os.path.splitext(file_name)[1].lower()
            if ext not in _FORMATS_BY_EXTENSION:
                raise ValueError(f"cannot tell the format of {file_name!r}; pass format=")
            code = _FORMATS_BY_EXTENSION[ext]
        elif format in _FORMATS_BY_NAME:
            code = _FORMATS_BY_NAME[format]
        else:
            raise ValueError(f"format must be one of {sorted(_FORMATS_BY_NAME)}")
        request = extractor_pb2.ImportMotionRequest(
            format=code, content=content, file_name=file_name, character=character,
            motion_class=motion_class, min_confidence=min_confidence, fps=fps,
            camera=extractor_pb2.Camera(azimuth_deg=azimuth, elevation_deg=elevation))
        request.joint_map.update(joint_map or {})
        reply = self._call("extractor", "ImportMotion", request)
        return Sequence.from_proto(reply.sequence, reply.warnings)

    # -- datasets ------------------------------------------------------------

    def create_dataset(self, name):
        return self._call("model", "CreateDataset", model_pb2.CreateDatasetRequest(name=name))

    def add_sequences(self, dataset, sequences, create_if_missing=True):
        """Adds labelled sequences (each with character and motion_class);
        returns their ids."""
        request = model_pb2.AddSequencesRequest(dataset=dataset,
                                                create_if_missing=create_if_missing)
        request.sequences.extend(s.to_proto() for s in sequences)
        return list(self._call("model", "AddSequences", request).ids)

    def list_datasets(self):
        return list(self._call("model", "ListDatasets", model_pb2.ListDatasetsRequest()).datasets)

    def get_dataset(self, name):
        return self._call("model", "GetDataset", model_pb2.GetDatasetRequest(name=name))

    def delete_dataset(self, name):
        self._call("model", "DeleteDataset", model_pb2.DeleteDatasetRequest(name=name))

    # -- training --------------------------------------------------------------

    def start_training(self, dataset, model, **options):
        """Starts a job; options are NnsfOptions fields (rank=, max_iter=,
        mode=, ...; common.proto). Returns the queued Job."""
        request = model_pb2.TrainRequest(dataset=dataset, model=model,
                                         options=common_pb2.NnsfOptions(**options))
        return Job.from_proto(self._call("model", "StartTraining", request).job)

    def watch_job(self, job_id, progress=None, timeout=None):
        """Follows a job until it ends, calling progress(TrainProgress) per
        event; returns the last Job."""
        last = None
        for event in self._stream("model", "WatchJob",
                                  model_pb2.WatchJobRequest(id=job_id), timeout):
            last = Job.from_proto(event.job)
            if progress is not None:
                has_point = event.HasField("point")
                progress(TrainProgress(job=last,
                                       objective=event.point.objective if has_point else np.nan,
                                       iteration=event.point.iteration if has_point else last.iteration))
        if last is None or not last.done:  # the stream ended early: ask
            last = self.get_job(job_id)
        return last

    def train(self, dataset, model, progress=None, timeout=None, **options):
        """start_training + watch_job; raises JobFailed unless SUCCEEDED."""
        job = self.start_training(dataset, model, **options)
        job = self.watch_job(job.id, progress, timeout)
        if job.state != "SUCCEEDED":
            raise JobFailed(job)
        return job

    def get_job(self, job_id):
        return Job.from_proto(self._call("model", "GetJob", model_pb2.GetJobRequest(id=job_id)))

    def cancel_job(self, job_id):
        return Job.from_proto(self._call("model", "CancelJob",
                                         model_pb2.CancelJobRequest(id=job_id)))

    def list_jobs(self):
        return [Job.from_proto(j) for j in
                self._call("model", "ListJobs", model_pb2.ListJobsRequest()).jobs]

    # -- models ----------------------------------------------------------------

    def list_models(self):
        return list(self._call("model", "ListModels", model_pb2.ListModelsRequest()).models)

    def get_model(self, name, version=0):
        return self._call("model", "GetModel",
                          model_pb2.GetModelRequest(name=name, version=version)).version

    def translate(self, model, source, target_character, source_character="", version=0,
                  encode_iter=0, template=False):
        """Character source_character's motion (default: source.character)
        in target_character's style; returns a Sequence (in template space
        when template=True)."""
        request = model_pb2.TranslateRequest(
            model=model, version=version, source=source.to_proto(),
            source_character=source_character, target_character=target_character,
            encode_iter=encode_iter)
        reply = self._call("model", "Translate", request)
        return Sequence.from_proto(reply.template_sequence if template else reply.sequence)

    def encode(self, model, sequence, character="", version=0, encode_iter=0):
        """The per-frame codes of a sequence: a #frames by rank array."""
        request = model_pb2.EncodeRequest(model=model, version=version,
                                          sequence=sequence.to_proto(),
                                          character=character or sequence.character,
                                          encode_iter=encode_iter)
        reply = self._call("model", "Encode", request)
        return np.array(reply.codes, dtype=np.float64).reshape(reply.num_frames, reply.rank)

    # -- renderer --------------------------------------------------------------

    def render(self, sequence, out=None, *, panels=(), titles=(), format=None, fps=0.0,
               width=0, height=0, background_color="", stored_character="",
               progress=None, timeout=None):
        """Renders a sequence (plus side-by-side panels) as skeletons, or as a
        stored drawn character. format "mp4" (default), "gif" or "png";
        width and height are each panel's (0 = 640).
        Returns the file's bytes (mp4/gif) or a list of PNG bytes (png);
        with out= a path, also writes it (mp4/gif: the file, atomically;
        png: out/frame_00000.png ...) and returns the path."""
        if format is None:
            format = "gif" if out and os.fspath(out).lower().endswith(".gif") else (
                "png" if out and os.path.isdir(out) else "mp4")
        if format not in _OUTPUTS:
            raise ValueError(f"format must be one of {sorted(_OUTPUTS)}")
        request = renderer_pb2.RenderRequest(
            sequence=sequence.to_proto(), format=_OUTPUTS[format], fps=fps,
            titles=list(titles), character_name=stored_character,
            style=renderer_pb2.RenderStyle(width=width, height=height,
                                           background_color=background_color))
        request.panels.extend(p.to_proto() for p in panels)
        pieces = []
        for chunk in self._stream("renderer", "Render", request, timeout):
            if chunk.data:
                pieces.append(chunk.data)
            if progress is not None:
                progress(RenderProgress(chunk.frames_done, chunk.frames_total))
        if format == "png":
            if out is not None:
                os.makedirs(out, exist_ok=True)
                for i, png in enumerate(pieces):
                    _write_atomically(os.path.join(out, f"frame_{i:05d}.png"), png)
                return out
            return pieces
        data = b"".join(pieces)
        if out is not None:
            _write_atomically(out, data)
            return out
        return data
