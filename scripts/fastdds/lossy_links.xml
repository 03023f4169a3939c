<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS profile for a graph across lossy links (README "Faults and limits"): reliable writers
     announce what they sent every 5 ms instead of Fast DDS's default 3 s, and answer a reader's
     NACK at once, so a lost sample is resent within a few ms. Lockstep with 5 % UDP loss at two of
     three hosts runs at about 100 steps/s with it and at about 2 steps/s without.
     Use: FASTRTPS_DEFAULT_PROFILES_FILE=scripts/fastdds/lossy_links.xml ./scripts/launch.sh ... -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="lossy_links_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>5000000</nanosec></heartbeatPeriod>
      <nackResponseDelay><sec>0</sec><nanosec>0</nanosec></nackResponseDelay>
    </times>
  </data_writer>
  <data_reader profile_name="lossy_links_reader" is_default_profile="true">
    <times>
      <heartbeatResponseDelay><sec>0</sec><nanosec>0</nanosec></heartbeatResponseDelay>
    </times>
  </data_reader>
</profiles>
