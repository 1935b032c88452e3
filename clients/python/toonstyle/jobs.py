"""What training and rendering report: a Job (model_pb2.Job as a
dataclass), the progress events given to callbacks, and JobFailed."""

from dataclasses import dataclass

from toonstyle.v1 import model_pb2


class JobFailed(Exception):
    """A training job ended FAILED or CANCELLED; ``job`` is its last state."""

    def __init__(self, job):
        self.job = job
        super().__init__(f"job {job.id} ({job.model}) {job.state}: {job.message}")


@dataclass
class Job:
    id: str
    model: str
    dataset: str
    state: str          # "QUEUED", "RUNNING", "SUCCEEDED", "FAILED", "CANCELLED"
    iteration: int
    max_iter: int
    objective: float
    stage: str
    message: str
    version: int        # the model version made, once SUCCEEDED
    total_iterations: int

    @property
    def done(self):
        return self.state in ("SUCCEEDED", "FAILED", "CANCELLED")

    @classmethod
    def from_proto(cls, msg):
        return cls(id=msg.id, model=msg.model, dataset=msg.dataset,
                   state=model_pb2.JobState.Name(msg.state).replace("JOB_STATE_", ""),
                   iteration=msg.iteration, max_iter=msg.max_iter, objective=msg.objective,
                   stage=msg.stage, message=msg.message, version=msg.version,
                   total_iterations=msg.total_iterations)


@dataclass
class TrainProgress:
    """One WatchJob event, given to a training progress callback."""
    job: Job
    objective: float     # the latest objective point's, NaN when none yet
    iteration: int

    @property
    def fraction(self):
        """Of the current stage (each stage counts its own iterations)."""
        if self.job.state == "SUCCEEDED":
            return 1.0
        return min(1.0, self.job.iteration / self.job.max_iter) if self.job.max_iter else 0.0


@dataclass
class RenderProgress:
    frames_done: int
    frames_total: int

    @property
    def fraction(self):
        return self.frames_done / self.frames_total if self.frames_total else 0.0
