"""`StepGate`: a training callback that tells a test "step N is done" and holds the run there
until the test's SIGTERM has arrived, so a kill lands at a known step without any sleep."""

from __future__ import annotations

import time
from pathlib import Path

from lightning.pytorch.callbacks import Callback


class StepGate(Callback):
    """After training step `at_step`, write the step number to `flag` (atomically), then wait
    (at most `timeout_s`) until Lightning has received SIGTERM; Lightning then stops at the end
    of this very batch."""

    def __init__(self, flag: str, at_step: int = 5, timeout_s: float = 120.0) -> None:
        self.flag, self.at_step, self.timeout_s = Path(flag), at_step, timeout_s

    def on_train_batch_end(self, trainer, *args) -> None:
        if trainer.global_step != self.at_step:
            return
        partial = self.flag.with_suffix(".partial")
        partial.write_text(str(trainer.global_step))
        partial.replace(self.flag)  # the test never reads a half-written flag
        deadline = time.monotonic() + self.timeout_s
        while not trainer.received_sigterm and time.monotonic() < deadline:
            time.sleep(0.05)
