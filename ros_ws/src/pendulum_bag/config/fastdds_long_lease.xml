<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS participant profile with a 120 s lease (Fast DDS's default is 20 s).

  A participant that sends no announcement for its lease duration is declared gone by the
  others: their writers drop its readers and what they send meanwhile is not delivered to it,
  even after it comes back. A recorder stopped for longer than 20 s (a debugger, a machine
  starved of CPU) is given up that way. Run the node processes with
    FASTRTPS_DEFAULT_PROFILES_FILE=$(ros2 pkg prefix pendulum_bag)/share/pendulum_bag/config/fastdds_long_lease.xml
  to tolerate stops up to 120 s; the cost is that a process killed without leaving (SIGKILL)
  is noticed only after as long, and a lockstep plant waits for its readers until then.
  See docs/recording.md.
-->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <participant profile_name="pendulum_long_lease" is_default_profile="true">
      <rtps>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>120</sec></leaseDuration>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
  </profiles>
</dds>
