// SPDX-License-Identifier: BSD-3-Clause
#include "vtkRBFOctreeConverter.h"

#include "vtkBitArray.h"
#include "vtkCellData.h"
#include "vtkDataArray.h"
#include "vtkDoubleArray.h"
#include "vtkFieldData.h"
#include "vtkFloatArray.h"
#include "vtkHyperTree.h"
#include "vtkHyperTreeGrid.h"
#include "vtkInformation.h"
#include "vtkInformationDoubleVectorKey.h"
#include "vtkIntArray.h"
#include "vtkNew.h"
#include "vtkObjectFactory.h"
#include "vtkStringArray.h"
#include "vtkUnsignedCharArray.h"
#include "vtkUnsignedShortArray.h"

#include "rbf/Bounds.h"
#include "rbf/Evaluate.h"
#include "rbf/FileFormat.h"
#include "rbf/Octree.h"
#include "rbf/RenderMemory.h"

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <sstream>
#include <vector>

vtkStandardNewMacro(vtkRBFOctreeConverter);
vtkInformationKeyRestrictedMacro(vtkRBFOctreeConverter, SOURCE_GEOMETRY, DoubleVector, 9);

namespace
{

const char* widthName(rbf::WidthMethod m)
{
  switch (m)
  {
    case rbf::WidthMethod::MLE:
      return "MLE";
    case rbf::WidthMethod::Iterative:
      return "iterative";
    case rbf::WidthMethod::Isotropic:
      return "isotropic";
  }
  return "unknown";
}

const char* thresholdName(rbf::ThresholdMode m)
{
  switch (m)
  {
    case rbf::ThresholdMode::NodeRMS:
      return "node RMS";
    case rbf::ThresholdMode::GlobalRMS:
      return "global RMS";
    case rbf::ThresholdMode::MaxAbsolute:
      return "max absolute";
  }
  return "unknown";
}

const char* constantName(rbf::ConstantMode m)
{
  switch (m)
  {
    case rbf::ConstantMode::Zero:
      return "zero";
    case rbf::ConstantMode::Minimum:
      return "minimum";
    case rbf::ConstantMode::Mean:
      return "mean";
  }
  return "unknown";
}

void addDoubles(vtkFieldData* fd, const char* name, const double* v, int n)
{
  vtkNew<vtkDoubleArray> a;
  a->SetName(name);
  a->SetNumberOfComponents(n);
  a->SetNumberOfTuples(1);
  for (int i = 0; i < n; ++i)
    a->SetComponent(0, i, v[i]);
  fd->RemoveArray(name);
  fd->AddArray(a);
}

void addInts(vtkFieldData* fd, const char* name, const int* v, int n)
{
  vtkNew<vtkIntArray> a;
  a->SetName(name);
  a->SetNumberOfComponents(n);
  a->SetNumberOfTuples(1);
  for (int i = 0; i < n; ++i)
    a->SetTypedComponent(0, i, v[i]);
  fd->RemoveArray(name);
  fd->AddArray(a);
}

// Reads an n-component single-tuple field array as doubles; integers above 2^53 do not occur.
bool getValues(vtkFieldData* fd, const char* name, double* v, int n, std::string* err)
{
  vtkDataArray* a = fd ? vtkDataArray::SafeDownCast(fd->GetAbstractArray(name)) : nullptr;
  if (!a || a->GetNumberOfComponents() != n || a->GetNumberOfTuples() < 1)
  {
    if (err)
    {
      std::ostringstream s;
      s << "field data array '" << name << "' (" << n << " components) is missing or malformed";
      *err = s.str();
    }
    return false;
  }
  for (int i = 0; i < n; ++i)
    v[i] = a->GetComponent(0, i);
  return true;
}

template <class ArrayT>
ArrayT* cellArray(vtkHyperTreeGrid* htg, const char* name, const char* type, int comps,
  vtkIdType minTuples, std::string* err)
{
  ArrayT* a = ArrayT::SafeDownCast(htg->GetCellData()->GetAbstractArray(name));
  if (!a || a->GetNumberOfComponents() != comps || a->GetNumberOfTuples() < minTuples)
  {
    if (err)
    {
      std::ostringstream s;
      s << "cell array '" << name << "' (" << comps << " components of type " << type
        << ", at least " << minTuples
        << " tuples) is missing or malformed";
      *err = s.str();
    }
    return nullptr;
  }
  return a;
}

bool fail(std::string* err, const std::string& msg)
{
  if (err)
    *err = msg;
  return false;
}

} // namespace

//------------------------------------------------------------------------------
void vtkRBFOctreeConverter::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
}

//------------------------------------------------------------------------------
void vtkRBFOctreeConverter::InfoToFieldData(const rbf::OctreeInfo& info, vtkFieldData* fd)
{
  if (!fd)
    return;
  addInts(fd, "RBFDimensions", info.dims, 3);
  addDoubles(fd, "RBFOrigin", info.origin, 3);
  addDoubles(fd, "RBFSpacing", info.spacing, 3);
  int log2N = static_cast<int>(info.log2N);
  addInts(fd, "RBFLog2N", &log2N, 1);
  double vr[2] = { info.valueMin, info.valueMax };
  addDoubles(fd, "RBFValueRange", vr, 2);
  double br[2] = { info.boundLo, info.boundHi };
  addDoubles(fd, "RBFBoundRange", br, 2);
  int fitInts[5] = { static_cast<int>(info.fit.widthMethod), static_cast<int>(info.fit.thresholdMode),
    static_cast<int>(info.fit.constantMode), static_cast<int>(info.fit.blend),
    static_cast<int>(info.fit.maxLevels) };
  addInts(fd, "RBFWidthMethod", fitInts + 0, 1);
  addInts(fd, "RBFThresholdMode", fitInts + 1, 1);
  addInts(fd, "RBFConstantMode", fitInts + 2, 1);
  addInts(fd, "RBFFitBlend", fitInts + 3, 1);
  addInts(fd, "RBFFitMaxLevels", fitInts + 4, 1);
  int refit = static_cast<int>(info.fit.refitIterations);
  addInts(fd, "RBFFitRefitIterations", &refit, 1);
  // The lattice the values lie on (0 the paper's 32-byte values, 1 compact): writing the
  // grid back keeps the file's encoding; the per-level weight scales follow from the values.
  int encoding = static_cast<int>(info.encoding);
  addInts(fd, "RBFNodeEncoding", &encoding, 1);
  addDoubles(fd, "RBFThreshold", &info.fit.threshold, 1);
  addDoubles(fd, "RBFRMSPercent", &info.results.rmsPercent, 1);
  addDoubles(fd, "RBFMaxPercent", &info.results.maxPercent, 1);
  addDoubles(fd, "RBFFitSeconds", &info.results.seconds, 1);

  std::ostringstream d;
  d << "RBF octree of a " << info.dims[0] << "x" << info.dims[1] << "x" << info.dims[2]
    << " volume; widths " << widthName(info.fit.widthMethod) << ", threshold "
    << 100.0 * info.fit.threshold << " % (" << thresholdName(info.fit.thresholdMode)
    << "), constant " << constantName(info.fit.constantMode) << ", blend " << info.fit.blend
    << (info.encoding == rbf::NodeEncoding::Compact ? "; compact nodes" : "; 32-byte nodes");
  if (info.results.rmsPercent >= 0)
    d << "; error RMS " << info.results.rmsPercent << " %, max " << info.results.maxPercent << " %";
  vtkNew<vtkStringArray> s;
  s->SetName("RBFDescription");
  s->InsertNextValue(d.str());
  fd->RemoveArray("RBFDescription");
  fd->AddArray(s);
}

//------------------------------------------------------------------------------
bool vtkRBFOctreeConverter::InfoFromFieldData(vtkFieldData* fd, rbf::OctreeInfo& info, std::string* err)
{
  if (!fd)
    return fail(err, "no field data");
  double v[3];
  if (!getValues(fd, "RBFDimensions", v, 3, err))
    return false;
  for (int a = 0; a < 3; ++a)
  {
    if (!(v[a] >= 1 && v[a] <= (1 << 24)))
      return fail(err, "RBFDimensions out of range");
    info.dims[a] = static_cast<int>(v[a]);
  }
  if (!getValues(fd, "RBFOrigin", info.origin, 3, err) ||
    !getValues(fd, "RBFSpacing", info.spacing, 3, err))
    return false;
  if (!getValues(fd, "RBFLog2N", v, 1, err))
    return false;
  if (!(v[0] >= 1 && v[0] <= rbf::MaxLevels))
    return fail(err, "RBFLog2N out of range");
  info.log2N = static_cast<uint32_t>(v[0]);
  if (!getValues(fd, "RBFValueRange", v, 2, err))
    return false;
  info.valueMin = v[0];
  info.valueMax = v[1];
  if (!getValues(fd, "RBFBoundRange", v, 2, err))
    return false;
  info.boundLo = v[0];
  info.boundHi = v[1];

  // Fit provenance is optional: a grid built by hand may lack it.
  rbf::FitParameters fit;
  rbf::FitResults res;
  if (getValues(fd, "RBFWidthMethod", v, 1, nullptr) && v[0] >= 0 && v[0] <= 2)
    fit.widthMethod = static_cast<rbf::WidthMethod>(static_cast<uint32_t>(v[0]));
  if (getValues(fd, "RBFThresholdMode", v, 1, nullptr) && v[0] >= 0 && v[0] <= 2)
    fit.thresholdMode = static_cast<rbf::ThresholdMode>(static_cast<uint32_t>(v[0]));
  if (getValues(fd, "RBFConstantMode", v, 1, nullptr) && v[0] >= 0 && v[0] <= 2)
    fit.constantMode = static_cast<rbf::ConstantMode>(static_cast<uint32_t>(v[0]));
  if (getValues(fd, "RBFFitBlend", v, 1, nullptr) && (v[0] == 1 || v[0] == 4 || v[0] == 8))
    fit.blend = static_cast<uint32_t>(v[0]);
  if (getValues(fd, "RBFFitMaxLevels", v, 1, nullptr) && v[0] >= 0 && v[0] <= rbf::MaxLevels)
    fit.maxLevels = static_cast<uint32_t>(v[0]);
  if (getValues(fd, "RBFFitRefitIterations", v, 1, nullptr) && v[0] >= 0 &&
    v[0] <= rbf::MaxRefitIterations)
    fit.refitIterations = static_cast<uint32_t>(v[0]);
  if (getValues(fd, "RBFThreshold", v, 1, nullptr) && std::isfinite(v[0]))
    fit.threshold = v[0];
  if (getValues(fd, "RBFRMSPercent", v, 1, nullptr))
    res.rmsPercent = v[0];
  if (getValues(fd, "RBFMaxPercent", v, 1, nullptr))
    res.maxPercent = v[0];
  if (getValues(fd, "RBFFitSeconds", v, 1, nullptr))
    res.seconds = v[0];
  info.encoding = getValues(fd, "RBFNodeEncoding", v, 1, nullptr) && v[0] == 1
    ? rbf::NodeEncoding::Compact
    : rbf::NodeEncoding::Paper32;
  fit.encoding = info.encoding;
  info.fit = fit;
  info.results = res;
  return true;
}

//------------------------------------------------------------------------------
void vtkRBFOctreeConverter::SetSourceGeometry(vtkInformation* outInfo, const rbf::OctreeInfo& info)
{
  if (!outInfo)
    return;
  double g[9];
  for (int a = 0; a < 3; ++a)
  {
    g[a] = info.dims[a];
    g[3 + a] = info.origin[a];
    g[6 + a] = info.spacing[a];
  }
  outInfo->Set(SOURCE_GEOMETRY(), g, 9);
}

//------------------------------------------------------------------------------
bool vtkRBFOctreeConverter::GetSourceGeometry(vtkInformation* inInfo, rbf::OctreeInfo& info)
{
  if (!inInfo || !inInfo->Has(SOURCE_GEOMETRY()) || inInfo->Length(SOURCE_GEOMETRY()) != 9)
    return false;
  const double* g = inInfo->Get(SOURCE_GEOMETRY());
  for (int a = 0; a < 3; ++a)
  {
    if (!(g[a] >= 1 && g[a] <= (1 << 24)) || !std::isfinite(g[3 + a]) || !std::isfinite(g[6 + a]) ||
      g[6 + a] == 0)
      return false;
  }
  for (int a = 0; a < 3; ++a)
  {
    info.dims[a] = static_cast<int>(g[a]);
    info.origin[a] = g[3 + a];
    info.spacing[a] = g[6 + a];
  }
  return true;
}

//------------------------------------------------------------------------------
bool vtkRBFOctreeConverter::IsRBFOctree(vtkHyperTreeGrid* htg)
{
  if (!htg || htg->GetDimension() != 3 || htg->GetBranchFactor() != 2 ||
    htg->GetMaxNumberOfTrees() != 1 || !htg->GetTree(0))
    return false;
  vtkCellData* cd = htg->GetCellData();
  return htg->GetFieldData() && htg->GetFieldData()->GetAbstractArray("RBFLog2N") &&
    cd->GetAbstractArray("w0") && cd->GetAbstractArray("w1") &&
    cd->GetAbstractArray("CentreCode") && cd->GetAbstractArray("OctreeSigma") &&
    cd->GetAbstractArray("BoundCode");
}

//------------------------------------------------------------------------------
bool vtkRBFOctreeConverter::ToHyperTreeGrid(const rbf::Octree& tree, vtkHyperTreeGrid* htg, std::string* err)
{
  if (!htg)
    return fail(err, "no output grid");
  std::string problem = tree.validate();
  if (!problem.empty())
    return fail(err, "invalid octree: " + problem);

  htg->Initialize();
  htg->GetCellData()->Initialize();
  htg->GetFieldData()->Initialize();
  htg->SetDimensions(2, 2, 2);
  htg->SetBranchFactor(2);
  vtkNew<vtkDoubleArray> coords[3];
  {
    double lo[3] = { 0, 0, 0 }, hi[3] = { 1, 1, 1 }, wlo[3], whi[3];
    tree.octreeToWorld(lo, wlo);
    tree.octreeToWorld(hi, whi);
    for (int a = 0; a < 3; ++a)
    {
      // Coordinates follow u, so child bit 0 is always the octree's lower half. A negative
      // spacing gives decreasing coordinates (VTK's cursors then carry a negative size and
      // GetBounds still reports min/max), which keeps every cell on its node's region.
      coords[a]->SetNumberOfTuples(2);
      coords[a]->SetValue(0, wlo[a]);
      coords[a]->SetValue(1, whi[a]);
    }
  }
  htg->SetXCoordinates(coords[0]);
  htg->SetYCoordinates(coords[1]);
  htg->SetZCoordinates(coords[2]);

  vtkHyperTree* ht = htg->GetTree(0, true);
  ht->SetGlobalIndexStart(0);

  const vtkIdType count = static_cast<vtkIdType>(tree.nodes.size());
  std::vector<int> depth(tree.nodes.size(), 0);
  std::vector<int> cell(3 * tree.nodes.size(), 0);
  // SubdivideLeaf appends the 8 children after the last vertex, so subdividing in BFS order
  // reproduces the strict BFS numbering that validate() guarantees: local == BFS index.
  for (vtkIdType i = 0; i < count; ++i)
  {
    const rbf::PackedNode& n = tree.nodes[i];
    if (n.firstChild == 0)
      continue;
    ht->SubdivideLeaf(i, static_cast<unsigned int>(depth[i]));
    for (int c = 0; c < 8; ++c)
    {
      const uint32_t ch = n.firstChild + c;
      depth[ch] = depth[i] + 1;
      cell[3 * ch + 0] = 2 * cell[3 * i + 0] + (c & 1);
      cell[3 * ch + 1] = 2 * cell[3 * i + 1] + ((c >> 1) & 1);
      cell[3 * ch + 2] = 2 * cell[3 * i + 2] + ((c >> 2) & 1);
    }
  }
  if (ht->GetNumberOfVertices() != count)
    return fail(err, "internal error: hyper tree vertex count differs from the node count");
  for (vtkIdType i = 0; i < count; ++i)
    if (tree.nodes[i].firstChild != 0 && ht->GetElderChildIndex(static_cast<unsigned int>(i)) !=
        static_cast<vtkIdType>(tree.nodes[i].firstChild))
      return fail(err, "internal error: hyper tree child numbering differs from breadth-first order");

  vtkNew<vtkFloatArray> w0, w1, centre, sigma, osigma, vmin, vmax;
  vtkNew<vtkIntArray> dep;
  vtkNew<vtkUnsignedCharArray> ccode;
  vtkNew<vtkUnsignedShortArray> bcode;
  w0->SetName("w0");
  w1->SetName("w1");
  centre->SetName("Centre");
  sigma->SetName("Sigma");
  osigma->SetName("OctreeSigma");
  vmin->SetName("Minimum");
  vmax->SetName("Maximum");
  dep->SetName("Depth");
  ccode->SetName("CentreCode");
  bcode->SetName("BoundCode");
  centre->SetNumberOfComponents(3);
  sigma->SetNumberOfComponents(3);
  osigma->SetNumberOfComponents(3);
  ccode->SetNumberOfComponents(3);
  bcode->SetNumberOfComponents(2);
  bcode->SetComponentName(0, "vmin");
  bcode->SetComponentName(1, "vmax");
  for (vtkDataArray* a : std::initializer_list<vtkDataArray*>{
         w0, w1, centre, sigma, osigma, vmin, vmax, dep, ccode, bcode })
    a->SetNumberOfTuples(count);

  const rbf::OctreeView view = tree.view();
  const double n = static_cast<double>(tree.cubeSide());
  for (vtkIdType i = 0; i < count; ++i)
  {
    const rbf::PackedNode& nd = tree.nodes[i];
    const double cellSize = 1.0 / static_cast<double>(1 << depth[i]);
    double u[3], world[3];
    for (int a = 0; a < 3; ++a)
      u[a] = (cell[3 * i + a] + rbf::dequantizeCentre(nd.mu[a])) * cellSize;
    tree.octreeToWorld(u, world);
    w0->SetValue(i, nd.w0);
    w1->SetValue(i, nd.w1);
    for (int a = 0; a < 3; ++a)
    {
      centre->SetTypedComponent(i, a, static_cast<float>(world[a]));
      sigma->SetTypedComponent(i, a, static_cast<float>(nd.sigma[a] * n * std::fabs(tree.info.spacing[a])));
      osigma->SetTypedComponent(i, a, nd.sigma[a]);
      ccode->SetTypedComponent(i, a, nd.mu[a]);
    }
    float lo, hi;
    rbf::nodeBounds(view, static_cast<uint32_t>(i), &lo, &hi);
    vmin->SetValue(i, lo);
    vmax->SetValue(i, hi);
    dep->SetValue(i, depth[i]);
    bcode->SetTypedComponent(i, 0, nd.vmin);
    bcode->SetTypedComponent(i, 1, nd.vmax);
  }
  vtkCellData* cd = htg->GetCellData();
  for (vtkDataArray* a : std::initializer_list<vtkDataArray*>{
         w0, w1, centre, sigma, vmin, vmax, dep, ccode, bcode, osigma })
    cd->AddArray(a);
  cd->SetActiveScalars("w1");

  vtkFieldData* fd = htg->GetFieldData();
  InfoToFieldData(tree.info, fd);
  std::vector<uint64_t> perLevel = tree.nodesPerLevel();
  {
    vtkNew<vtkDoubleArray> a; // doubles: exact up to 2^53 nodes, and ParaView shows them plainly
    a->SetName("RBFNodesPerLevel");
    for (uint64_t c : perLevel)
      a->InsertNextValue(static_cast<double>(c));
    fd->AddArray(a);
  }
  int levels = static_cast<int>(perLevel.size());
  addInts(fd, "RBFLevels", &levels, 1);
  double countD = static_cast<double>(count), bytes = 32.0 * static_cast<double>(count);
  addDoubles(fd, "RBFCount", &countD, 1);
  // The skip grid, where the octree has one, as the file's section (compressed, with the key
  // of the nodes it belongs to), so that it travels to the writer and the mapper.
  std::vector<unsigned char> section;
  if (rbf::hasSkipGrid(tree))
  {
    section = rbf::encodeSkipGridSection(tree, err);
    if (section.empty())
      return false;
    vtkNew<vtkUnsignedCharArray> a;
    a->SetName("RBFSkipGrid");
    a->SetNumberOfValues(static_cast<vtkIdType>(section.size()));
    std::copy(section.begin(), section.end(), a->GetPointer(0));
    fd->AddArray(a);
  }
  // RBFNodeBytes: the nodes as held in memory (32 bytes each, whatever the file's encoding);
  // RBFFileBytes: the .rbf file in the octree's encoding, with its skip-grid section
  // (Docs/FileFormat.md).
  addDoubles(fd, "RBFNodeBytes", &bytes, 1);
  double fileBytes = static_cast<double>(rbf::fileSizeFor(tree) + section.size());
  addDoubles(fd, "RBFFileBytes", &fileBytes, 1);
  // What vtkRBFVolumeMapper will hold on the host to render it (CPU backend, default skip
  // grid depth; its GetVolumeMemorySize), so that ParaView's Information panel shows it.
  const rbf::RenderMemory rm = rbf::plannedRenderMemory(
    tree, rbf::preferredSkipGridDepth, rbf::tailBoundsWanted(false, levels));
  double renderBytes = static_cast<double>(rm.octree()),
         gridBytes = static_cast<double>(rm.skipGrid);
  addDoubles(fd, "RBFRenderMemoryBytes", &renderBytes, 1);
  addDoubles(fd, "RBFSkipGridBytes", &gridBytes, 1);
  htg->Modified();
  return true;
}

//------------------------------------------------------------------------------
bool vtkRBFOctreeConverter::FromHyperTreeGrid(
  vtkHyperTreeGrid* htg, rbf::Octree& tree, std::string* err, std::string* gridProblem)
{
  if (!htg)
    return fail(err, "no input grid");
  if (htg->GetDimension() != 3 || htg->GetBranchFactor() != 2)
    return fail(err, "the grid is not a 3D hyper tree grid of branch factor 2");
  unsigned int cd3[3];
  htg->GetCellDims(cd3);
  if (cd3[0] != 1 || cd3[1] != 1 || cd3[2] != 1 || htg->GetMaxNumberOfTrees() != 1)
    return fail(err, "the grid must have exactly one root cell (dimensions 2,2,2)");
  vtkHyperTree* ht = htg->GetTree(0);
  if (!ht)
    return fail(err, "the grid has no tree");
  const vtkIdType vertices = ht->GetNumberOfVertices();
  if (vertices < 1)
    return fail(err, "the tree has no cells");
  if (vertices >= static_cast<vtkIdType>(0xFFFFFFF0u))
    return fail(err, "too many cells for 32-bit child indices");

  rbf::Octree out;
  if (!InfoFromFieldData(htg->GetFieldData(), out.info, err))
    return false;

  // Every global index must address a tuple; find the largest.
  vtkIdType maxGlobal = -1;
  for (vtkIdType v = 0; v < vertices; ++v)
  {
    vtkIdType g = ht->GetGlobalIndexFromLocal(v);
    if (g < 0)
      return fail(err, "a cell has a negative global index");
    maxGlobal = std::max(maxGlobal, g);
  }
  const vtkIdType tuples = maxGlobal + 1;
  vtkFloatArray* w0 = cellArray<vtkFloatArray>(htg, "w0", "float", 1, tuples, err);
  vtkFloatArray* w1 = w0 ? cellArray<vtkFloatArray>(htg, "w1", "float", 1, tuples, err) : nullptr;
  vtkUnsignedCharArray* cc = w1 ? cellArray<vtkUnsignedCharArray>(htg, "CentreCode", "uint8", 3, tuples, err) : nullptr;
  vtkUnsignedShortArray* bc = cc ? cellArray<vtkUnsignedShortArray>(htg, "BoundCode", "uint16", 2, tuples, err) : nullptr;
  vtkFloatArray* os = bc ? cellArray<vtkFloatArray>(htg, "OctreeSigma", "float", 3, tuples, err) : nullptr;
  if (!os)
    return false;
  vtkBitArray* mask = htg->HasMask() ? htg->GetMask() : nullptr;

  // Breadth-first walk of the tree structure; the HTG's own vertex numbering may differ.
  std::vector<vtkIdType> order;
  order.reserve(static_cast<size_t>(vertices));
  order.push_back(0);
  out.nodes.reserve(static_cast<size_t>(vertices));
  uint64_t next = 1;
  for (size_t k = 0; k < order.size(); ++k)
  {
    const vtkIdType v = order[k];
    const vtkIdType g = ht->GetGlobalIndexFromLocal(v);
    if (mask && g < mask->GetNumberOfTuples() && mask->GetValue(g))
      return fail(err, "the grid has masked cells; an RBF octree has none");
    rbf::PackedNode n{};
    n.w0 = w0->GetValue(g);
    n.w1 = w1->GetValue(g);
    for (int a = 0; a < 3; ++a)
    {
      n.mu[a] = cc->GetTypedComponent(g, a);
      n.sigma[a] = os->GetTypedComponent(g, a);
    }
    n.pad = 0;
    n.vmin = bc->GetTypedComponent(g, 0);
    n.vmax = bc->GetTypedComponent(g, 1);
    n.firstChild = 0;
    if (!ht->IsLeaf(v))
    {
      const vtkIdType elder = ht->GetElderChildIndex(static_cast<unsigned int>(v));
      if (elder <= 0 || elder + 8 > vertices || order.size() + 8 > static_cast<size_t>(vertices))
        return fail(err, "the tree's child indices are inconsistent");
      n.firstChild = static_cast<uint32_t>(next);
      next += 8;
      for (int c = 0; c < 8; ++c)
        order.push_back(elder + c);
    }
    out.nodes.push_back(n);
  }
  std::string problem = out.validate();
  if (!problem.empty())
    return fail(err, "invalid RBF octree: " + problem);
  // A stored grid is taken only where it belongs to exactly these nodes (a filter upstream
  // may have changed them); otherwise the octree goes on without one.
  vtkUnsignedCharArray* grid =
    vtkUnsignedCharArray::SafeDownCast(htg->GetFieldData()->GetAbstractArray("RBFSkipGrid"));
  std::string why;
  if (grid && grid->GetNumberOfComponents() == 1 &&
    !rbf::decodeSkipGridSection(
      grid->GetPointer(0), static_cast<size_t>(grid->GetNumberOfValues()), out, &why))
  {
    if (gridProblem)
      *gridProblem = why;
  }
  else if (htg->GetFieldData()->GetAbstractArray("RBFSkipGrid") && !grid && gridProblem)
    *gridProblem = "field data RBFSkipGrid is not an unsigned char array";
  tree = std::move(out);
  return true;
}
