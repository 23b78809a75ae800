<?xml version="1.0" encoding="UTF-8" ?>
<!--
Fast DDS default participant profile of the WIRES harness and its node processes
(wires_bringup.graph sets FASTRTPS_DEFAULT_PROFILES_FILE to this file unless the user has set
it). Only the start-up discovery differs from Fast DDS's defaults (Fast DDS XML profiles,
"DiscoveryConfig": initialAnnouncements count 5, period 100 ms; announcements every 3 s after).

A participant created after another's initial announcements ended found it only at that one's
next periodic announcement: the node processes of a run, created over 2-3 s while they import,
waited about 2.6 s for their readers. Announcing every 100 ms for 5 s covers a whole start-up:
a 1 s flight as processes took about 6.2 s instead of 8.4 (docs/DESIGN.md section 4).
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
                </discovery_config>
            </builtin>
        </rtps>
    </participant>
</profiles>
