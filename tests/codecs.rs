//! State files as users' tools write them: Parquet with every codec
//! (snappy is the default of pyarrow, pandas and DuckDB; lz4 of polars'
//! option; gzip, brotli, zstd, none), v1 and v2 data pages, dictionary
//! encoding and tiny row groups all give `pardyn inverse` the efforts of
//! the same states read from CSV, bit for bit.

use std::path::Path;
use std::sync::Arc;

use arrow::array::{Array, Float64Array};
use arrow::datatypes::{DataType, Field, Schema};
use arrow::record_batch::RecordBatch;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::arrow::ArrowWriter;
use parquet::basic::{BrotliLevel, Compression, GzipLevel, ZstdLevel};
use parquet::file::properties::{WriterProperties, WriterVersion};

use crate::support::{ok, root, run, s, tmp};

const SEED: &str = "workloads/robots/seed.toml";
const STATES: &str = "workloads/states/seed-paper.csv";

/// The shipped state file as an Arrow batch of its 18 state columns.
fn states() -> RecordBatch {
    let table = pardyn::io::read_states(&root().join(STATES)).expect("the shipped states");
    let fields: Vec<Field> = pardyn::State::COLUMNS
        .iter()
        .map(|c| Field::new(*c, DataType::Float64, false))
        .collect();
    let columns = table
        .columns
        .iter()
        .map(|c| Arc::new(Float64Array::from(c.clone())) as Arc<dyn Array>)
        .collect();
    RecordBatch::try_new(Arc::new(Schema::new(fields)), columns).expect("batch")
}

fn write(path: &Path, batch: &RecordBatch, props: WriterProperties) {
    let file = std::fs::File::create(path).expect("create");
    let mut w = ArrowWriter::try_new(file, batch.schema(), Some(props)).expect("writer");
    w.write(batch).expect("write");
    w.close().expect("close");
}

/// The `tau_1..tau_6` columns of an output file.
fn efforts(path: &Path) -> Vec<Vec<u64>> {
    let file = std::fs::File::open(path).expect("open");
    let reader = ParquetRecordBatchReaderBuilder::try_new(file)
        .expect("parquet")
        .build()
        .expect("reader");
    let batches: Vec<RecordBatch> = reader.map(|b| b.expect("batch")).collect();
    (1..=6)
        .map(|i| {
            batches
                .iter()
                .flat_map(|b| {
                    let c = b
                        .column_by_name(&format!("tau_{i}"))
                        .expect("tau column")
                        .as_any()
                        .downcast_ref::<Float64Array>()
                        .expect("f64");
                    (0..c.len())
                        .map(|r| {
                            if c.is_valid(r) {
                                c.value(r).to_bits()
                            } else {
                                0
                            }
                        })
                        .collect::<Vec<_>>()
                })
                .collect()
        })
        .collect()
}

fn inverse(states: &Path, out: &Path) -> Vec<Vec<u64>> {
    ok(run(&[
        "inverse",
        "--robot",
        SEED,
        "--states",
        s(states),
        "--out",
        s(out),
        "-q",
    ]));
    efforts(out)
}

#[test]
fn every_codec_and_page_layout_gives_the_efforts_of_the_csv() {
    let dir = tmp();
    let reference = inverse(&root().join(STATES), &dir.path().join("reference.parquet"));
    assert_eq!(reference[0].len(), 401);
    let batch = states();
    let cases: Vec<(&str, WriterProperties)> = vec![
        (
            "snappy",
            WriterProperties::builder()
                .set_compression(Compression::SNAPPY)
                .build(),
        ),
        (
            "gzip",
            WriterProperties::builder()
                .set_compression(Compression::GZIP(GzipLevel::default()))
                .build(),
        ),
        (
            "brotli",
            WriterProperties::builder()
                .set_compression(Compression::BROTLI(BrotliLevel::default()))
                .build(),
        ),
        (
            "lz4-hadoop",
            WriterProperties::builder()
                .set_compression(Compression::LZ4)
                .build(),
        ),
        (
            "lz4-raw",
            WriterProperties::builder()
                .set_compression(Compression::LZ4_RAW)
                .build(),
        ),
        (
            "zstd",
            WriterProperties::builder()
                .set_compression(Compression::ZSTD(ZstdLevel::default()))
                .build(),
        ),
        (
            "none",
            WriterProperties::builder()
                .set_compression(Compression::UNCOMPRESSED)
                .build(),
        ),
        (
            "v2-pages-dictionary",
            WriterProperties::builder()
                .set_writer_version(WriterVersion::PARQUET_2_0)
                .set_dictionary_enabled(true)
                .set_compression(Compression::SNAPPY)
                .build(),
        ),
        (
            "tiny-row-groups",
            WriterProperties::builder()
                .set_max_row_group_row_count(Some(7))
                .set_data_page_row_count_limit(3)
                .build(),
        ),
    ];
    for (name, props) in cases {
        let path = dir.path().join(format!("{name}.parquet"));
        write(&path, &batch, props);
        let got = inverse(&path, &dir.path().join(format!("out-{name}.parquet")));
        assert!(got == reference, "{name}: efforts differ from the CSV's");
    }
}
