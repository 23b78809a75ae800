<?xml version="1.0" encoding="UTF-8" ?>
<!--
Fast DDS default participant profile of the node processes of a run with node events (kills,
stops: wires_bringup.graph.process_env with shared_memory=False, ROS_AUTOMATIC_DISCOVERY_RANGE
SYSTEM_DEFAULT so that rmw_fastrtps leaves the transports to this file): UDPv4 on the loopback
interface only, no shared memory, discovery by unicast to 127.0.0.1 (no multicast: the metatraffic
unicast locator given), as localhost discovery confines it. The discovery announcements are
fastdds_profile.xml's (test_graph holds the two equal).

Why: a process killed (SIGKILL, a crash) while it holds the lock of one of its Fast DDS 2.14
shared-memory ports leaves that lock held; a writer of another process that then regenerates
the port waits on it for ever (SharedMemManager::Port::regenerate_port, in publish: a plant
hung so in 1 of 29 kill-and-restart runs of test_restart, found by its stack).

maxInitialPeersRange: the participant ports of 127.0.0.1 each participant announces itself to
(Fast DDS's default is 4; a run has six participants, five node processes and the harness, and
a restarted node's is one more while the killed one's lease runs).
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <transport_descriptors>
        <transport_descriptor>
            <transport_id>wires_loopback_udp</transport_id>
            <type>UDPv4</type>
            <interfaceWhiteList>
                <address>127.0.0.1</address>
            </interfaceWhiteList>
            <maxInitialPeersRange>32</maxInitialPeersRange>
        </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="wires_participant_loopback_udp" is_default_profile="true">
        <rtps>
            <userTransports>
                <transport_id>wires_loopback_udp</transport_id>
            </userTransports>
            <useBuiltinTransports>false</useBuiltinTransports>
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
                <metatrafficUnicastLocatorList>
                    <locator>
                        <udpv4>
                            <address>127.0.0.1</address>
                        </udpv4>
                    </locator>
                </metatrafficUnicastLocatorList>
                <initialPeersList>
                    <locator>
                        <udpv4>
                            <address>127.0.0.1</address>
                        </udpv4>
                    </locator>
                </initialPeersList>
            </builtin>
        </rtps>
    </participant>
</profiles>
