"""
Bag I/O throughput: messages per second written and read, against baselines in the same run.

Writing: our BagWriter against rosbags' rosbag2 MCAP writer, both with 1 MiB chunks and
the same chunk compression (zstd, as ``tetrabot record`` writes by default; and none),
both timed to the file's close. Ours does more per file than rosbags: chunk and summary
CRCs (the MCAP spec's), summary offsets, and an fsync at close. Reading: our robust
scan (``open_bag``, which checks chunk CRCs) against the mcap library's indexed reader
with ``validate_crcs=True``, on the same file. The rounds are interleaved and each rate
is the best of ``ROUNDS`` (the machine is shared; the best is the least disturbed).
12 pressures as a Float64MultiArray (the pressure driver's command) at 100 Hz is 100
messages per second: every number should be orders of magnitude above that.
"""

from pathlib import Path
import tempfile
import time

from mcap.reader import make_reader
import numpy as np
from rosbags.rosbag2 import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.rosbag2 import Writer as RosbagsWriter
from rosbags.typesys import get_typestore, Stores
from tetrabot_ros.bag import BagWriter, open_bag

N = 50_000
ROUNDS = 3
TYPE = 'std_msgs/msg/Float64MultiArray'
T0 = 1_700_000_000_000_000_000


def rate(run):
    """Messages per second of ``run()``, which returns how many it handled."""
    start = time.perf_counter()
    count = run()
    return count / (time.perf_counter() - start)


def write_ours(path, compression, data, definition):
    """Write N messages with our BagWriter; return N."""
    with BagWriter(path, compression=compression) as bag:
        bag.add_topic('/pressures', TYPE, definition=definition)
        for k in range(N):
            bag.write('/pressures', data, T0 + k * 10_000_000)
    return N


def write_rosbags(path, compression, data, store):
    """Write N messages with rosbags' MCAP writer (zstd: chunk compression); return N."""
    writer = RosbagsWriter(path, version=9, storage_plugin=StoragePlugin.MCAP)
    if compression == 'zstd':
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    with writer:
        conn = writer.add_connection('/pressures', TYPE, typestore=store)
        for k in range(N):
            writer.write(conn, T0 + k * 10_000_000, data)
    return N


def read_ours(path):
    """Count the messages of ``path`` with open_bag."""
    return sum(1 for _ in open_bag(path))


def read_mcap(path):
    """Count the messages of ``path`` with mcap's indexed reader, CRCs checked."""
    with open(path / f'{path.name}_0.mcap', 'rb') as stream:
        return sum(1 for _ in make_reader(stream, validate_crcs=True).iter_messages())


def main():
    """Print write and read rates and their ratios to the baselines."""
    store = get_typestore(Stores.ROS2_JAZZY)
    layout = store.types['std_msgs/msg/MultiArrayLayout'](dim=[], data_offset=0)
    msg = store.types[TYPE](layout=layout, data=np.linspace(0.5, 3.0, 12))
    data = bytes(store.serialize_cdr(msg, TYPE))
    definition = store.generate_msgdef(TYPE, ros_version=2)[0]
    for compression in ('zstd', 'none'):
        best = {'ours': 0.0, 'rosbags': 0.0, 'read': 0.0, 'mcap': 0.0}
        for round_ in range(ROUNDS):
            with tempfile.TemporaryDirectory() as tmp:
                ours, theirs = Path(tmp) / 'ours', Path(tmp) / 'theirs'
                runs = {'ours': lambda: write_ours(ours, compression, data, definition),
                        'rosbags': lambda: write_rosbags(theirs, compression, data, store),
                        'read': lambda: read_ours(ours), 'mcap': lambda: read_mcap(ours)}
                order = ['ours', 'rosbags'] if round_ % 2 == 0 else ['rosbags', 'ours']
                for name in order + ['read', 'mcap']:
                    best[name] = max(best[name], rate(runs[name]))
                size = (ours / 'ours_0.mcap').stat().st_size
        print(f'{compression:4s} write: {best["ours"]:8.0f} msg/s  (rosbags writer '
              f'{best["rosbags"]:.0f} msg/s, ratio {best["ours"] / best["rosbags"]:.2f}); '
              f'{size / N:.1f} bytes/msg on disk for {len(data)} bytes of CDR')
        print(f'{compression:4s} read:  {best["read"]:8.0f} msg/s  (mcap indexed reader '
              f'{best["mcap"]:.0f} msg/s, ratio {best["read"] / best["mcap"]:.2f})')


if __name__ == '__main__':
    main()
