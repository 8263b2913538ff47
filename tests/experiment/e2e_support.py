"""Shared by the end-to-end tests: the tiny `slowfeat train` command (the primary task with a
fresh configuration every episode, the compact network, a 2,000-transition replay so that a
resume state is ~25 MB, learning from step 100 in batches of 8: gradient steps are most of these
tests' time, and what they check does not depend on the batch; validation and test sets of 4
configurations) and the check that a file is a whole slowfeat blob."""
import struct
import zlib


def tiny_train(episodes, checkpoint_every, resume_every, seed):
    """The tiny `slowfeat train` command line, without --out."""
    return ["train", "--task", "primary", "--fresh", "--episodes", str(episodes),
            "--checkpoint-every", str(checkpoint_every), "--resume-every", str(resume_every), "--seed", str(seed),
            "--set", "network=compact", "--set", "dqn.replay_capacity=2000", "--set", "dqn.learning_starts=100",
            "--set", "dqn.batch=8",
            "--set", "evaluation.validation_configs=4", "--set", "evaluation.test_configs=4"]


def blob_ok(data):
    """A whole slowfeat blob (firmware_core/include/slowfeat/core/blob.h): magic, the declared
    total size, the trailing CRC-32 (zlib's) of every byte before it."""
    if len(data) < 36 or data[:4] != b"SFBL":
        return False
    total = struct.unpack_from("<I", data, 28)[0]
    return total == len(data) and zlib.crc32(data[:-4]) == struct.unpack_from("<I", data, len(data) - 4)[0]
