"""
Bag I/O throughput: messages per second written and read, against baselines in the same run.

Writing: our BagWriter (zstd chunks, as ``tetrabot record`` uses it) against rosbags'
rosbag2 MCAP writer. Reading: our robust linear scan (``open_bag``) against the mcap
library's indexed reader. 12 pressures as a Float64MultiArray (the pressure
driver's command) at 100 Hz is 100 messages per second: both numbers should be
orders of magnitude above that.
"""

from pathlib import Path
import tempfile
import time

from mcap.reader import make_reader
import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer as RosbagsWriter
from rosbags.typesys import get_typestore, Stores
from tetrabot_ros.bag import BagWriter, open_bag

N = 50_000
TYPE = 'std_msgs/msg/Float64MultiArray'


def main():
    """Print write and read rates and their ratios to the baselines."""
    store = get_typestore(Stores.ROS2_JAZZY)
    layout = store.types['std_msgs/msg/MultiArrayLayout'](dim=[], data_offset=0)
    msg = store.types[TYPE](layout=layout, data=np.linspace(0.5, 3.0, 12))
    data = bytes(store.serialize_cdr(msg, TYPE))
    definition = store.generate_msgdef(TYPE, ros_version=2)[0]
    t0 = 1_700_000_000_000_000_000
    with tempfile.TemporaryDirectory() as tmp:
        ours = Path(tmp) / 'ours'
        start = time.perf_counter()
        with BagWriter(ours, compression='zstd') as bag:
            bag.add_topic('/pressures', TYPE, definition=definition)
            for k in range(N):
                bag.write('/pressures', data, t0 + k * 10_000_000)
        ours_write = N / (time.perf_counter() - start)

        start = time.perf_counter()
        with RosbagsWriter(Path(tmp) / 'theirs', version=9,
                           storage_plugin=StoragePlugin.MCAP) as writer:
            conn = writer.add_connection('/pressures', TYPE, typestore=store)
            for k in range(N):
                writer.write(conn, t0 + k * 10_000_000, data)
        rosbags_write = N / (time.perf_counter() - start)

        start = time.perf_counter()
        count = sum(1 for _ in open_bag(ours))
        ours_read = count / (time.perf_counter() - start)
        assert count == N

        start = time.perf_counter()
        with open(ours / 'ours_0.mcap', 'rb') as stream:
            count = sum(1 for _ in make_reader(stream).iter_messages())
        mcap_read = count / (time.perf_counter() - start)
        size = (ours / 'ours_0.mcap').stat().st_size
    print(f'bag write: {ours_write:10.0f} msg/s  (rosbags writer {rosbags_write:.0f} msg/s, '
          f'ratio {ours_write / rosbags_write:.2f}); {size / N:.1f} bytes/msg on disk '
          f'for {len(data)} bytes of CDR')
    print(f'bag read:  {ours_read:10.0f} msg/s  (mcap indexed reader {mcap_read:.0f} msg/s, '
          f'ratio {ours_read / mcap_read:.2f})')


if __name__ == '__main__':
    main()
