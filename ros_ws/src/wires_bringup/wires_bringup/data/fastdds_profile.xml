<?xml version="1.0" encoding="UTF-8" ?>
<!--
Fast DDS default participant profile of the WIRES harness and its node processes
(wires_bringup.graph sets FASTRTPS_DEFAULT_PROFILES_FILE to this file unless the user has set
it). Only the discovery announcements differ from Fast DDS's defaults (Fast DDS XML profiles,
"DiscoveryConfig": initialAnnouncements count 5, period 100 ms; leaseAnnouncement 3 s after).

A participant created after another's initial announcements ended found it only at that one's
next periodic announcement: the node processes of a run, created over 2-3 s while they import,
waited about 2.6 s for their readers. Announcing every 100 ms for 5 s covers a whole start-up:
a 1 s flight as processes took about 6.2 s instead of 8.4 (docs/DESIGN.md section 4).

A node process restarted mid-flight hears of the others only at their periodic announcement
(their initial ones are long over): every 1 s instead of 3 s, a restarted controller or guidance
waited 0.08-1.41 s for its readers (mean 0.64 s) instead of 0.08-3.27 s (mean 1.23 s; 32 and 24
restarts, test_restart).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <participant profile_name="wires_participant" is_default_profile="true">
        <rtps>
            <builtin>
                <discovery_config>
                    <initialAnnouncements>
                        <count>50</count>
                        <period>
                            <sec>0</sec>
                            <nanosec>100000000</nanosec>
                        </period>
                    </initialAnnouncements>
                    <leaseAnnouncement>
                        <sec>1</sec>
                        <nanosec>0</nanosec>
                    </leaseAnnouncement>
                </discovery_config>
            </builtin>
        </rtps>
    </participant>
</profiles>
