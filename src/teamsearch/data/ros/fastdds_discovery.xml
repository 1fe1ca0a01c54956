<?xml version="1.0" encoding="UTF-8"?>
<!--
  teamsearch's Fast DDS participant profile: faster discovery of late joiners.

  The teamsearch ROS nodes point Fast DDS at this file (FASTDDS_DEFAULT_PROFILES_FILE, and
  FASTRTPS_DEFAULT_PROFILES_FILE for Fast DDS 2.x) unless you set either variable yourself, have a
  DEFAULT_FASTDDS_PROFILES.xml in the working directory, select another RMW, or set
  TEAMSEARCH_DDS_PROFILE=0. It holds one participant profile and no topic profiles: the nodes'
  QoS (latched map and plans, sensor streams) is the one the code sets.

  Why: a participant that joins a running team announces itself at once and the others answer
  at once, but the joiner does not act on that first answer; it learns about each of them from
  their next periodic announcement, every 3 s by default. benchmarks/bench_discovery.py (12 late
  joiners, loopback): Fast DDS's defaults up to 2.8 s, this profile up to 1.2 s, for three
  times the periodic discovery traffic (BENCHMARKS.md, "ROS 2 discovery").
  Element names: Fast DDS XML reference, DomainParticipant profiles, discovery_config.
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <participant profile_name="teamsearch_participant" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <!-- periodic announcement to every discovered participant (Fast DDS default 3 s) -->
            <leaseAnnouncement>
              <sec>1</sec>
              <nanosec>0</nanosec>
            </leaseAnnouncement>
            <!-- how long others keep this participant without hearing from it (default 20 s) -->
            <leaseDuration>
              <sec>10</sec>
              <nanosec>0</nanosec>
            </leaseDuration>
            <!-- the burst of announcements at start (Fast DDS default: 5 every 100 ms) -->
            <initialAnnouncements>
              <count>5</count>
              <period>
                <sec>0</sec>
                <nanosec>100000000</nanosec>
              </period>
            </initialAnnouncements>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
