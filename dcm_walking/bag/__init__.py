"""dcm_walking.bag: crash-safe rosbag2 (MCAP, metadata v9) bags, pure Python (no rclpy / DDS).

Writer:   BagWriter(path, chunk_size=1 MiB, flush_period_s=1.0, compression='zstd')
              .add_topic(name, type, qos_profile) / .write(topic, cdr, log_time_ns) / .close()
Reading:  read_messages(bag, topics=None) -> (topic, type, log_time_ns, cdr) ; open_reader(bag)
Recovery: inspect(bag) / recover(bag, out=None) -> RecoveryReport
CLI:      python -m dcm_walking.bag {info,recover} BAG
"""
from .reader import BagReader, bag_schemas, mcap_files, open_reader, read_messages
from .recover import RecoveryReport, format_info, inspect, recover
from .writer import BagWriter, BagWriterError

__all__ = ['BagWriter', 'BagWriterError', 'BagReader', 'RecoveryReport', 'bag_schemas',
           'format_info', 'inspect', 'mcap_files', 'open_reader', 'read_messages', 'recover']
