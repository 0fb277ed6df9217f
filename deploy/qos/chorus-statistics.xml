<?xml version="1.0" encoding="UTF-8"?>
<!-- chorus-shm-udp.xml plus the Fast DDS statistics module: every participant started with
     this file publishes the _fastdds_statistics_* topics listed in "fastdds.statistics" (read
     them with: chorus-monitor status --transport). Same transports as chorus-shm-udp.xml,
     endpoint profiles in chorus-endpoints.xml; statistics cost some CPU and traffic (history latency: one sample per
     received sample), so use it to diagnose, not by default. -->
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
                <propertiesPolicy>
                    <properties>
                        <property>
                            <name>fastdds.statistics</name>
                            <value>HISTORY_LATENCY_TOPIC;PUBLICATION_THROUGHPUT_TOPIC;SUBSCRIPTION_THROUGHPUT_TOPIC;RTPS_SENT_TOPIC;RTPS_LOST_TOPIC;RESENT_DATAS_TOPIC;HEARTBEAT_COUNT_TOPIC;ACKNACK_COUNT_TOPIC;GAP_COUNT_TOPIC;DATA_COUNT_TOPIC;PHYSICAL_DATA_TOPIC</value>
                        </property>
                    </properties>
                </propertiesPolicy>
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
