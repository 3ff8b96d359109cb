<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profile of the tools' own processes (walk.py's goals and pushes, send_goal.py),
     loaded through FASTRTPS_DEFAULT_PROFILES_FILE by dcm_walking.ros.fast_acks_default unless
     the user set a profile file. It holds fastdds_graph.xml's participant (the same 0.5 s
     announcement period: keep the two equal) and a data-writer heartbeat period of 20 ms: a
     reliable writer learns that its readers hold a message at the next heartbeat, every 3 s by
     Fast DDS's default, so each wait_for_all_acked (every walk's start, every send_goal) took
     3 s; with 20 ms it takes about 20 ms. The ROS QoS of each endpoint
     (msgs_spec/contract.yaml) is applied on top, as without this file. The graph's nodes load
     fastdds_graph.xml instead: they never wait for acks. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="dcm_walking_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseAnnouncement>
              <sec>0</sec>
              <nanosec>500000000</nanosec>
            </leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <data_writer profile_name="dcm_walking_tools_writer" is_default_profile="true">
      <times>
        <heartbeatPeriod>
          <sec>0</sec>
          <nanosec>20000000</nanosec>
        </heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
