<?xml version="1.0" encoding="UTF-8"?>
<!-- chorus default QoS: shared memory + UDPv4 on one host (and UDP to other hosts).
     Participant profile "chorus.participant"; the endpoint profiles (picked by name,
     chorus.<topic>.<role>, see docs/distributed.md, "Topics and QoS") are in chorus-endpoints.xml. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
    <profiles>
        <transport_descriptors>
            <transport_descriptor>
                <transport_id>chorus_shm</transport_id>
                <type>SHM</type>
                <segment_size>4194304</segment_size>
                <port_queue_capacity>512</port_queue_capacity>
            </transport_descriptor>
            <transport_descriptor>
                <transport_id>chorus_udp</transport_id>
                <type>UDPv4</type>
            </transport_descriptor>
        </transport_descriptors>

        <participant profile_name="chorus.participant">
            <rtps>
                <userTransports>
                    <transport_id>chorus_shm</transport_id>
                    <transport_id>chorus_udp</transport_id>
                </userTransports>
                <useBuiltinTransports>false</useBuiltinTransports>
                <builtin>
                    <discovery_config>
                        <leaseDuration><sec>4</sec></leaseDuration>
                        <!-- 16 announcements a lease: see chorus-udp.xml. -->
                        <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
                    </discovery_config>
                </builtin>
            </rtps>
        </participant>
    </profiles>
</dds>
