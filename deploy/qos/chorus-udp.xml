<?xml version="1.0" encoding="UTF-8"?>
<!-- chorus QoS for several hosts: UDPv4 only (multicast discovery), its endpoint profiles are
     in chorus-endpoints.xml. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <profiles>
        <transport_descriptors>
            <transport_descriptor>
                <transport_id>chorus_udp</transport_id>
                <type>UDPv4</type>
                <sendBufferSize>4194304</sendBufferSize>
                <receiveBufferSize>4194304</receiveBufferSize>
            </transport_descriptor>
        </transport_descriptors>

        <participant profile_name="chorus.participant">
            <rtps>
                <userTransports>
                    <transport_id>chorus_udp</transport_id>
                </userTransports>
                <useBuiltinTransports>false</useBuiltinTransports>
                <builtin>
                    <discovery_config>
                        <leaseDuration><sec>4</sec></leaseDuration>
                        <!-- A peer (and a discovery server, for its clients) drops a participant it has not
                             heard for the lease. 16 announcements a lease: with 4 (one a second) a loss burst
                             of 10% under load lost 3-4 in a row now and then, and the actor dropped a live
                             learner, which missed the steps written until it was matched again
                             (multihost.packet_loss_discovery, docs/reliability.md). -->
                        <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
                    </discovery_config>
                </builtin>
            </rtps>
        </participant>
    </profiles>
</dds>
