<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profile of every process of the graph (the nodes, and through fastdds_tools.xml the
     tools), loaded through FASTRTPS_DEFAULT_PROFILES_FILE by dcm_walking.ros.init() unless the
     user set a profile file. Only the participant's announcement period changes, 3 s (Fast DDS's
     default) -> 0.5 s. A participant announces itself a few times in its first 0.5 s and then
     once per period; one that starts after a peer's first announcements found that peer only at
     the peer's next periodic announcement, so the graph's five processes, started together,
     waited up to 3 s for each other. Measured on this 2-core machine: launch to the bridge's
     first step 5.1-5.6 s -> 2.3-3.5 s (docs/design.md, "Discovery: a 0.5 s announcement period"). The
     lease duration (20 s) and the QoS of every endpoint are unchanged. -->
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
  </profiles>
</dds>
